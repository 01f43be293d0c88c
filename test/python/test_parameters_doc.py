"""doc/parameters.md is generated from the code and current; config/cmhanet.yaml
lists exactly the parameters the node reads."""
import subprocess
import sys

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import parameters_doc  # noqa: E402


def test_the_config_lists_exactly_what_the_node_reads(tool):
    tool("registration_node")  # it prints the parameter tables
    in_config = {name for _, name, _, _ in parameters_doc.yaml_entries()[0]}
    read = {entry["name"] for entry in parameters_doc.table()}
    assert read - in_config == set(), "in the parameter tables but missing from config/cmhanet.yaml"
    assert in_config - read == set(), "in config/cmhanet.yaml but never read by the node"


def test_every_number_and_choice_has_its_range_in_the_table(tool):
    """A number without bounds, or a string without choices or a rule, would take any value."""
    tool("registration_node")
    unbounded = [e["name"] for e in parameters_doc.table()
                 if e["type"] in ("int", "double", "list") and (e["min"] is None or e["max"] is None)]
    assert unbounded == []


def test_doc_parameters_is_current(tool):
    tool("cmhanet_register")  # the tools' --help goes into the file: they must be built
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "parameters_doc.py"), "--check"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr


def test_the_config_holds_the_tables_defaults(tool):
    """Each parameter's value in config/cmhanet.yaml is its table's default, which
    the node and the tools both start from."""
    import yaml
    tool("registration_node")
    config = yaml.safe_load((ROOT / "config" / "cmhanet.yaml").read_text())
    differ = {}
    for entry in parameters_doc.table():
        expected = yaml.safe_load(entry["default"]) if entry["default"] != "" else ""
        if config.get(entry["name"]) != expected:
            differ[entry["name"]] = (config.get(entry["name"]), expected)
    assert differ == {}, "config/cmhanet.yaml value vs the table's default"

