"""edtsim.yamldump writes PyYAML's text, with libyaml only where the two agree."""

from __future__ import annotations

import digests
import pytest
import yaml

from edtsim import __version__, bag, yamldump
from edtsim.fixed_condition import is_fixed_condition
from edtsim.recorder import TIME_CONVENTION
from edtsim.scenario import load_scenario, read_yaml
from edtwire.qos import CLOCK_QOS, SIGNAL_QOS
from edtwire.topics import CLOCK_TOPIC, CLOCK_TYPE, topic_map

OPTIONS = {"sort_keys": False, "default_flow_style": False}


def _same(data, width):
    assert yamldump.safe_dump(data, width=width, **OPTIONS) == yaml.safe_dump(data, width=width, **OPTIONS)


@pytest.mark.parametrize("width", [100, 1000])
def test_the_scenario_library_is_written_as_pyyaml_writes_it(width):
    paths = [p for p in digests.scenario_files() if not is_fixed_condition(read_yaml(p))]
    assert len(paths) > 40
    for path in paths:
        _same(load_scenario(path).canonical(), width)


def test_the_rosbag2_metadata_is_written_as_pyyaml_writes_it_and_with_libyaml():
    channels = [(CLOCK_TOPIC, CLOCK_TYPE, [CLOCK_QOS])] + [(s.topic, s.msg_type, [SIGNAL_QOS]) for s in topic_map()]
    custom = bag.custom_data(
        __version__, scenario="baseline", scenario_digest="ab" * 32, status="completed", time_convention=TIME_CONVENTION
    )
    info = bag.BagInfo("run.mcap", bag.bag_topics(channels, {}), 0, 86_400 * 10**9, custom)
    node = bag.bag_metadata(info)
    assert yamldump._unfoldable(node, 1000)  # the fast path is the one taken for a recording
    assert bag.dump_yaml(node) == yaml.safe_dump(node, width=1000, **OPTIONS)


@pytest.mark.parametrize(
    "text",
    [
        "Thesis §5.8: mixed mode, UL/LL = 20/19.5 kW in eclipse, thrust power solved to hold the semimajor axis.",
        'quotes " and \\ backslashes ' * 12,
        "a line\nbreak",
        "tab\there",
        "é" * 60,
        "😀" * 30,
        "plain words " * 40,
        "k" * 150,
    ],
)
@pytest.mark.parametrize("width", [80, 100, 1000])
def test_strings_that_libyaml_folds_differently_are_left_to_pyyaml(text, width):
    _same({"description": text, "nested": [{"name": text, text[:120]: 1.5}]}, width)


def test_values_that_are_not_plain_data_go_to_pyyaml():
    assert not yamldump._unfoldable({"x": object()}, 1000)
    with pytest.raises(yaml.representer.RepresenterError):
        yamldump.safe_dump({"x": object()})
