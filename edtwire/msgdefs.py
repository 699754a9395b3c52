"""ROS 2 message definitions (``.msg`` text) of the types edtsim records, and the
"complete message definition" rosbag2 stores as an MCAP schema (encoding ``ros2msg``).

The ``.msg`` texts are the ROS 2 interface files as shipped by ``std_msgs``,
``geometry_msgs``, ``builtin_interfaces`` and ``rosgraph_msgs`` (ROS 2 Jazzy/Kilted), kept
here so that recording does not need the ROS 2 packages.  :func:`full_definition` follows
rosbag2's ``LocalMessageDefinitionSource::get_full_text``: the root text, then every
dependency not yet seen, depth first in sorted name order, each preceded by ``\n``, a line
of 80 ``=`` and ``MSG: <type as written in the field>``.

:func:`message_class` is the rclpy class of a type name (needs the ROS 2 message packages).
"""

from __future__ import annotations

import importlib
import re

from components.contract import EdtsimError

MSG_TEXT: dict[str, str] = {
    "builtin_interfaces/msg/Time": (
        "# This message communicates ROS Time defined here:\n"
        "# https://design.ros2.org/articles/clock_and_time.html\n"
        "\n"
        "# The seconds component, valid over all int32 values.\n"
        "int32 sec\n"
        "\n"
        "# The nanoseconds component, valid in the range [0, 1e9).\n"
        "uint32 nanosec\n"
    ),
    "std_msgs/msg/Header": (
        "# Standard metadata for higher-level stamped data types.\n"
        "# This is generally used to communicate timestamped data\n"
        "# in a particular coordinate frame.\n"
        "\n"
        "# Two-integer timestamp that is expressed as seconds and nanoseconds.\n"
        "builtin_interfaces/Time stamp\n"
        "\n"
        "# Transform frame with which this data is associated.\n"
        "string frame_id\n"
    ),
    "std_msgs/msg/Float64": (
        "# This was originally provided as an example message.\n"
        "# It is deprecated as of Foxy\n"
        "# It is recommended to create your own semantically meaningful message.\n"
        "# However if you would like to continue using this please use the equivalent in example_msgs.\n"
        "\n"
        "float64 data\n"
    ),
    "std_msgs/msg/Int32": (
        "# This was originally provided as an example message.\n"
        "# It is deprecated as of Foxy\n"
        "# It is recommended to create your own semantically meaningful message.\n"
        "# However if you would like to continue using this please use the equivalent in example_msgs.\n"
        "\n"
        "int32 data\n"
    ),
    "std_msgs/msg/Bool": (
        "# This was originally provided as an example message.\n"
        "# It is deprecated as of Foxy\n"
        "# It is recommended to create your own semantically meaningful message.\n"
        "# However if you would like to continue using this please use the equivalent in example_msgs.\n"
        "\n"
        "bool data\n"
    ),
    "geometry_msgs/msg/Vector3": (
        "# This represents a vector in free space.\n"
        "\n"
        "# This is semantically different than a point.\n"
        "# A vector is always anchored at the origin.\n"
        "# When a transform is applied to a vector, only the rotational component is applied.\n"
        "\n"
        "float64 x\n"
        "float64 y\n"
        "float64 z\n"
    ),
    "geometry_msgs/msg/Vector3Stamped": (
        "# This represents a Vector3 with reference coordinate frame and timestamp\n"
        "\n"
        "# Note that this follows vector semantics with it always anchored at the origin,\n"
        "# so the rotational elements of a transform are the only parts applied when transforming.\n"
        "\n"
        "std_msgs/Header header\n"
        "Vector3 vector\n"
    ),
    "rosgraph_msgs/msg/Clock": (
        "# This message communicates the current time.\n"
        "#\n"
        "# For more information, see https://design.ros2.org/articles/clock_and_time.html.\n"
        "builtin_interfaces/Time clock\n"
    ),
}

DELIMITER = "=" * 80 + "\n"

_PRIMITIVES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
    }
)
# the field-type pattern of rosbag2 (first token of a line, optional array suffix)
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


def _normalise(name: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` → ``pkg/msg/Type`` (key of :data:`MSG_TEXT`)."""
    parts = name.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name


def _dependencies(text: str, package: str) -> set[str]:
    deps = set()
    for match in _FIELD_TYPE.finditer(text):
        t = match.group(1)
        if t not in _PRIMITIVES:
            deps.add(t if "/" in t else f"{package}/{t}")
    return deps


def dependencies(msg_type: str, texts: dict[str, str] | None = None) -> list[str]:
    """Message-typed fields of ``msg_type``, as rosbag2 names them (``pkg/Type``), sorted."""
    texts = MSG_TEXT if texts is None else texts
    return sorted(_dependencies(texts[_normalise(msg_type)], msg_type.split("/")[0]))


def full_definition(msg_type: str, texts: dict[str, str] | None = None) -> str:
    """The complete ``ros2msg`` definition of ``msg_type`` exactly as rosbag2 writes it.

    ``texts`` maps ``pkg/msg/Type`` to ``.msg`` text (default: :data:`MSG_TEXT`); the tests
    pass the files of an installed ROS 2 share directory to check the embedded copies.
    """
    texts = MSG_TEXT if texts is None else texts
    seen: set[str] = set()

    def append(name: str) -> str:
        out = texts[_normalise(name)]
        for dep in dependencies(name, texts):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + DELIMITER + f"MSG: {dep}\n" + append(dep)
        return out

    return append(msg_type)


class MessageTypeError(EdtsimError, LookupError):
    """A type name is malformed or its ROS 2 message package is not installed."""


def message_class(msg_type: str):
    """The rclpy message class of ``pkg/msg/Type`` (or ``pkg/Type``); needs the ROS 2 message package."""
    parts = msg_type.split("/")
    if len(parts) == 2:
        parts.insert(1, "msg")
    if len(parts) != 3:
        raise MessageTypeError(f"{msg_type!r} is not a ROS 2 type name (pkg/msg/Type)")
    pkg, kind, name = parts
    try:
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ImportError, AttributeError):
        raise MessageTypeError(
            f"message type {msg_type} is not installed; install ros-{pkg.replace('_', '-')} (the 'ros' extra)"
        ) from None


# --- scene messages of the recording (issue 11: Map and 3-D panels) ---------------------------------
# Field definitions of ROS 2 Kilted (sensor_msgs, tf2_msgs, visualization_msgs, geometry_msgs,
# std_msgs, builtin_interfaces), constants included, so that the schemas of run.mcap are complete
# whether or not a wheel ships these packages (tf2_msgs has none on PyPI: its text is the field
# list); the types a wheel ships carry its exact text (comments included; tests/test_recorder.py
# compares them).
MSG_TEXT.update(
    {
        "builtin_interfaces/msg/Duration": (
            "# Duration defines a period between two time points.\n"
            "# Messages of this datatype are of ROS Time following this design:\n"
            "# https://design.ros2.org/articles/clock_and_time.html\n"
            "\n"
            "# Seconds component, range is valid over any possible int32 value.\n"
            "int32 sec\n"
            "\n"
            "# Nanoseconds component in the range of [0, 1e9).\n"
            "uint32 nanosec\n"
        ),
        "geometry_msgs/msg/Point": (
            "# This contains the position of a point in free space\nfloat64 x\nfloat64 y\nfloat64 z\n"
        ),
        "geometry_msgs/msg/Pose": (
            "# A representation of pose in free space, composed of position and orientation.\n"
            "\n"
            "Point position\n"
            "Quaternion orientation\n"
        ),
        "geometry_msgs/msg/Quaternion": (
            "# This represents an orientation in free space in quaternion form.\n"
            "\n"
            "float64 x 0\n"
            "float64 y 0\n"
            "float64 z 0\n"
            "float64 w 1\n"
        ),
        "geometry_msgs/msg/Transform": (
            "# This represents the transform between two coordinate frames in free space.\n"
            "\n"
            "Vector3 translation\n"
            "Quaternion rotation\n"
        ),
        "geometry_msgs/msg/TransformStamped": (
            "# This expresses a transform from coordinate frame header.frame_id\n"
            "# to the coordinate frame child_frame_id at the time of header.stamp\n"
            "#\n"
            "# This message is mostly used by the\n"
            '# <a href="https://docs.ros.org/en/rolling/p/tf2/">tf2</a> package.\n'
            "# See its documentation for more information.\n"
            "#\n"
            "# The child_frame_id is necessary in addition to the frame_id\n"
            "# in the Header to communicate the full reference for the transform\n"
            "# in a self contained message.\n"
            "\n"
            "# The frame id in the header is used as the reference frame of this transform.\n"
            "std_msgs/Header header\n"
            "\n"
            "# The frame id of the child frame to which this transform points.\n"
            "string child_frame_id\n"
            "\n"
            "# Translation and rotation in 3-dimensions of child_frame_id from header.frame_id.\n"
            "Transform transform\n"
        ),
        "sensor_msgs/msg/CompressedImage": (
            "# This message contains a compressed image.\n"
            "\n"
            "std_msgs/Header header # Header timestamp should be acquisition time of image\n"
            "                             # Header frame_id should be optical frame of camera\n"
            "                             # origin of frame should be optical center of cameara\n"
            "                             # +x should point to the right in the image\n"
            "                             # +y should point down in the image\n"
            "                             # +z should point into to plane of the image\n"
            "\n"
            "string format                # Specifies the format of the data\n"
            "                             # Acceptable values differ by the image transport used:\n"
            "                             # - compressed_image_transport:\n"
            "                             #     ORIG_PIXFMT; CODEC compressed [COMPRESSED_PIXFMT]\n"
            "                             #   where:\n"
            "                             #   - ORIG_PIXFMT is pixel format of the raw image, i.e.\n"
            "                             #     the content of sensor_msgs/Image/encoding with\n"
            "                             #     values from include/sensor_msgs/image_encodings.h\n"
            "                             #   - CODEC is one of [jpeg, png, tiff]\n"
            "                             #   - COMPRESSED_PIXFMT is only appended for color images\n"
            "                             #     and is the pixel format used by the compression\n"
            "                             #     algorithm. Valid values for jpeg encoding are:\n"
            "                             #     [bgr8, rgb8]. Valid values for png encoding are:\n"
            "                             #     [bgr8, rgb8, bgr16, rgb16].\n"
            "                             #   If the field is empty or does not correspond to the\n"
            "                             #   above pattern, the image is treated as bgr8 or mono8\n"
            "                             #   jpeg image (depending on the number of channels).\n"
            "                             # - compressed_depth_image_transport:\n"
            "                             #     ORIG_PIXFMT; compressedDepth CODEC\n"
            "                             #   where:\n"
            "                             #   - ORIG_PIXFMT is pixel format of the raw image, i.e.\n"
            "                             #     the content of sensor_msgs/Image/encoding with\n"
            "                             #     values from include/sensor_msgs/image_encodings.h\n"
            "                             #     It is usually one of [16UC1, 32FC1].\n"
            "                             #   - CODEC is one of [png, rvl]\n"
            "                             #   If the field is empty or does not correspond to the\n"
            "                             #   above pattern, the image is treated as png image.\n"
            "                             # - Other image transports can store whatever values they\n"
            "                             #   need for successful decoding of the image. Refer to\n"
            "                             #   documentation of the other transports for details.\n"
            "\n"
            "uint8[] data                 # Compressed image buffer\n"
        ),
        "sensor_msgs/msg/NavSatFix": (
            "# Navigation Satellite fix for any Global Navigation Satellite System\n"
            "#\n"
            "# Specified using the WGS 84 reference ellipsoid\n"
            "\n"
            "# header.stamp specifies the ROS time for this measurement (the\n"
            "#        corresponding satellite time may be reported using the\n"
            "#        sensor_msgs/TimeReference message).\n"
            "#\n"
            "# header.frame_id is the frame of reference reported by the satellite\n"
            "#        receiver, usually the location of the antenna.  This is a\n"
            "#        Euclidean frame relative to the vehicle, not a reference\n"
            "#        ellipsoid.\n"
            "std_msgs/Header header\n"
            "\n"
            "# Satellite fix status information.\n"
            "NavSatStatus status\n"
            "\n"
            "# Latitude [degrees]. Positive is north of equator; negative is south.\n"
            "float64 latitude\n"
            "\n"
            "# Longitude [degrees]. Positive is east of prime meridian; negative is west.\n"
            "float64 longitude\n"
            "\n"
            "# Altitude [m]. Positive is above the WGS 84 ellipsoid\n"
            "# (quiet NaN if no altitude is available).\n"
            "float64 altitude\n"
            "\n"
            "# Position covariance [m^2] defined relative to a tangential plane\n"
            "# through the reported position. The components are East, North, and\n"
            "# Up (ENU), in row-major order.\n"
            "#\n"
            "# Beware: this coordinate system exhibits singularities at the poles.\n"
            "float64[9] position_covariance\n"
            "\n"
            "# If the covariance of the fix is known, fill it in completely. If the\n"
            "# GPS receiver provides the variance of each measurement, put them\n"
            "# along the diagonal. If only Dilution of Precision is available,\n"
            "# estimate an approximate covariance from that.\n"
            "\n"
            "uint8 COVARIANCE_TYPE_UNKNOWN = 0\n"
            "uint8 COVARIANCE_TYPE_APPROXIMATED = 1\n"
            "uint8 COVARIANCE_TYPE_DIAGONAL_KNOWN = 2\n"
            "uint8 COVARIANCE_TYPE_KNOWN = 3\n"
            "\n"
            "uint8 position_covariance_type\n"
        ),
        "sensor_msgs/msg/NavSatStatus": (
            "# Navigation Satellite fix status for any Global Navigation Satellite System.\n"
            "#\n"
            "# Whether to output an augmented fix is determined by both the fix\n"
            "# type and the last time differential corrections were received.  A\n"
            "# fix is valid when status >= STATUS_FIX.\n"
            "\n"
            "int8 STATUS_UNKNOWN = -2        # status is not yet set\n"
            "int8 STATUS_NO_FIX =  -1        # unable to fix position\n"
            "int8 STATUS_FIX =      0        # unaugmented fix\n"
            "int8 STATUS_SBAS_FIX = 1        # with satellite-based augmentation\n"
            "int8 STATUS_GBAS_FIX = 2        # with ground-based augmentation\n"
            "\n"
            "int8 status -2 # STATUS_UNKNOWN\n"
            "\n"
            "# Bits defining which Global Navigation Satellite System signals were\n"
            "# used by the receiver.\n"
            "\n"
            "uint16 SERVICE_UNKNOWN = 0  # Remember service is a bitfield, so checking (service & SERVICE_UNKNOWN) "
            "will not work. Use == instead.\n"
            "uint16 SERVICE_GPS =     1\n"
            "uint16 SERVICE_GLONASS = 2\n"
            "uint16 SERVICE_COMPASS = 4      # includes BeiDou.\n"
            "uint16 SERVICE_GALILEO = 8\n"
            "\n"
            "uint16 service\n"
        ),
        "std_msgs/msg/ColorRGBA": ("float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n"),
        "tf2_msgs/msg/TFMessage": ("geometry_msgs/TransformStamped[] transforms\n"),
        "visualization_msgs/msg/Marker": (
            "# See:\n"
            "#  - http://www.ros.org/wiki/rviz/DisplayTypes/Marker\n"
            "#  - http://www.ros.org/wiki/rviz/Tutorials/Markers%3A%20Basic%20Shapes\n"
            "#\n"
            "# for more information on using this message with rviz.\n"
            "\n"
            "int32 ARROW=0\n"
            "int32 CUBE=1\n"
            "int32 SPHERE=2\n"
            "int32 CYLINDER=3\n"
            "int32 LINE_STRIP=4\n"
            "int32 LINE_LIST=5\n"
            "int32 CUBE_LIST=6\n"
            "int32 SPHERE_LIST=7\n"
            "int32 POINTS=8\n"
            "int32 TEXT_VIEW_FACING=9\n"
            "int32 MESH_RESOURCE=10\n"
            "int32 TRIANGLE_LIST=11\n"
            "int32 ARROW_STRIP=12\n"
            "\n"
            "int32 ADD=0\n"
            "int32 MODIFY=0\n"
            "int32 DELETE=2\n"
            "int32 DELETEALL=3\n"
            "\n"
            "# Header for timestamp and frame id.\n"
            "std_msgs/Header header\n"
            "# Namespace in which to place the object.\n"
            "# Used in conjunction with id to create a unique name for the object.\n"
            "string ns\n"
            "# Object ID used in conjunction with the namespace for manipulating and deleting the object later.\n"
            "int32 id\n"
            "# Type of object.\n"
            "int32 type\n"
            "# Action to take; one of:\n"
            "#  - 0 add/modify an object\n"
            "#  - 1 (deprecated)\n"
            "#  - 2 deletes an object (with the given ns and id)\n"
            "#  - 3 deletes all objects (or those with the given ns if any)\n"
            "int32 action\n"
            "# Pose of the object with respect the frame_id specified in the header.\n"
            "geometry_msgs/Pose pose\n"
            "# Scale of the object; 1,1,1 means default (usually 1 meter square).\n"
            "geometry_msgs/Vector3 scale\n"
            "# Color of the object; in the range: [0.0-1.0]\n"
            "std_msgs/ColorRGBA color\n"
            "# How long the object should last before being automatically deleted.\n"
            "# 0 indicates forever.\n"
            "builtin_interfaces/Duration lifetime\n"
            "# If this marker should be frame-locked, i.e. retransformed into its frame every timestep.\n"
            "bool frame_locked\n"
            "\n"
            "# Only used if the type specified has some use for them (eg. POINTS, LINE_STRIP, ARROW_STRIP, etc.)\n"
            "geometry_msgs/Point[] points\n"
            "# Only used if the type specified has some use for them (eg. POINTS, LINE_STRIP, etc.)\n"
            "# The number of colors provided must either be 0 or equal to the number of points provided.\n"
            "# NOTE: alpha is not yet used\n"
            "std_msgs/ColorRGBA[] colors\n"
            "\n"
            "# Texture resource is a special URI that can either reference a texture file in\n"
            "# a format acceptable to (resource retriever)[https://docs.ros.org/en/rolling/p/resource_retriever/]\n"
            "# or an embedded texture via a string matching the format:\n"
            '#   "embedded://texture_name"\n'
            "string texture_resource\n"
            "# An image to be loaded into the rendering engine as the texture for this marker.\n"
            "# This will be used iff texture_resource is set to embedded.\n"
            "sensor_msgs/CompressedImage texture\n"
            "# Location of each vertex within the texture; in the range: [0.0-1.0]\n"
            "UVCoordinate[] uv_coordinates\n"
            "\n"
            "# Only used for text markers\n"
            "string text\n"
            "\n"
            "# Only used for MESH_RESOURCE markers.\n"
            "# Similar to texture_resource, mesh_resource uses resource retriever to load a mesh.\n"
            "# Optionally, a mesh file can be sent in-message via the mesh_file field. If doing so,\n"
            "# use the following format for mesh_resource:\n"
            '#   "embedded://mesh_name"\n'
            "string mesh_resource\n"
            "MeshFile mesh_file\n"
            "bool mesh_use_embedded_materials\n"
        ),
        "visualization_msgs/msg/MarkerArray": ("Marker[] markers\n"),
        "visualization_msgs/msg/MeshFile": (
            "# Used to send raw mesh files.\n"
            "\n"
            "# The filename is used for both debug purposes and to provide a file extension\n"
            "# for whatever parser is used.\n"
            "string filename\n"
            "\n"
            "# This stores the raw text of the mesh file.\n"
            "uint8[] data\n"
        ),
        "visualization_msgs/msg/UVCoordinate": (
            "# Location of the pixel as a ratio of the width of a 2D texture.\n"
            "# Values should be in range: [0.0-1.0].\n"
            "float32 u\n"
            "float32 v\n"
        ),
    }
)
