"""doc/parameters.md is generated from the code and current; config/cmhanet.yaml
lists exactly the parameters the node reads."""
import subprocess
import sys

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import parameters_doc  # noqa: E402


def test_the_config_lists_exactly_what_the_node_reads(tool):
    tool("cmhanet_register")  # it prints the registration parameter table
    in_config = {name for _, name, _, _ in parameters_doc.yaml_entries()[0]}
    read = set(parameters_doc.ranges()) | {entry["name"] for entry in parameters_doc.table()}
    assert read - in_config == set(), "read by node_options.cpp but missing from config/cmhanet.yaml"
    assert in_config - read == set(), "in config/cmhanet.yaml but never read by the node"


def test_every_range_the_node_enforces_is_described():
    assert all(text != "see meaning" or name in ("tracker_step_noise", "marker_target_offset")
               for name, text in parameters_doc.ranges().items())


def test_doc_parameters_is_current(tool):
    tool("cmhanet_register")  # the tools' --help goes into the file: they must be built
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "parameters_doc.py"), "--check"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr


def test_the_config_holds_the_tables_defaults(tool):
    """config/cmhanet.yaml says "defaults shown": each registration parameter's value
    there is the table's default, which the node and the tools both start from."""
    import yaml
    tool("cmhanet_register")
    config = yaml.safe_load((ROOT / "config" / "cmhanet.yaml").read_text())
    differ = {}
    for entry in parameters_doc.table():
        expected = yaml.safe_load(entry["default"])
        if config.get(entry["name"]) != expected:
            differ[entry["name"]] = (config.get(entry["name"]), expected)
    assert differ == {}, "config/cmhanet.yaml value vs the table's default"

