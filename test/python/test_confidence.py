"""The registrar's confidence (models/cmhanet.confidence.json, fitted by
bench/research/fit_confidence.py): the C++ inference gives what the fitting code
predicts for the same evidence, on the shipped frames and both front ends, and the
file belongs to the shipped model."""
import json
import subprocess
import sys

import cmhanet_py
import numpy as np

from conftest import ROOT

sys.path.insert(0, str(ROOT / "bench" / "research"))
import fit_confidence  # noqa: E402

MODEL = ROOT / "models" / "cmhanet.pt"
CONFIDENCE = ROOT / "models" / "cmhanet.confidence.json"


def bench_records(tool, data, tmp_path, *extra):
    out = tmp_path / "bench.json"
    subprocess.run([tool("cmhanet_bench"), "--frames", str(data), "--pairs", str(data / "pairs.txt"), "--limit", "4",
                    "--model", str(MODEL), "--json", str(out), *extra], check=True, capture_output=True, timeout=900)
    return json.loads(out.read_text())["pairs"]


def test_cpp_confidence_is_the_fitted_models(tool, data, tmp_path):
    fitted = json.loads(CONFIDENCE.read_text())
    for front_end, extra in (("classical", ()), ("network", ("--method", "cmhanet", "--classical-fallback", "false"))):
        records = bench_records(tool, data, tmp_path, *extra)
        x = np.asarray(cmhanet_py.confidence_features(json.dumps(records)))
        expected = fit_confidence.predict(fitted["front_ends"][front_end], x)
        said = np.array([r["confidence"] for r in records], float)
        assert np.all((said >= 0) & (said <= 1))
        np.testing.assert_allclose(said, expected, rtol=0, atol=1e-9)
        threshold = fitted["min_confidence"]
        assert [r["confident"] for r in records] == [bool(c >= threshold) for c in said]


def test_the_confidence_file_is_the_shipped_models():
    fitted = json.loads(CONFIDENCE.read_text())
    assert fitted["model_hash"] == cmhanet_py.file_hash(str(MODEL))
    assert fitted["features"] == list(cmhanet_py.confidence_feature_names())
    assert not any("val" in name or "cabinet" in name for name in fitted["fitted_on"])
