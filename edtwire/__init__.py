"""What the application and both adapters share on the wire: topic map, message definitions,
CDR codec, QoS profiles (plain data), the signal layout and the component-class loader.

Imports only ``components`` and message/serialisation libraries; never ``edtsim``, ``fmus``
or ``ros2_nodes`` (import-linter contract).  ``layout`` and ``loader`` go into every FMU.
"""
