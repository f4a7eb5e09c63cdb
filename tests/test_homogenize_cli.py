"""``python -m homogenize {predict,model,stats}``: JSON out, one-line errors, status 2."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from homogenize import case_distribution, closed_form, model, predict, synthetic_table, write_contacts
from homogenize.cli import main

ROOT = Path(__file__).resolve().parents[1]
R, KN, KT, DENSITY = 1e-3, 1.5e7, 1.0e7, 6.0e5
MODEL_ARGS = ["--density", str(DENSITY), "--radius", str(R), "--kn", str(KN), "--kt", str(KT)]


@pytest.fixture()
def contacts(tmp_path):
    tab = synthetic_table(case_distribution(2, 3.0), 2000, R, DENSITY, KN, KT, np.random.default_rng(2))
    return write_contacts(tmp_path / "contacts.csv", tab)[0], tab


def run_module(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "homogenize", *args], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=120)


def test_module_predict_and_model_print_json(contacts):
    path, tab = contacts
    p = run_module("predict", "--contacts", str(path), "--scheme", "static")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["E1"] == pytest.approx(predict(tab, "static").E1, rel=1e-12)
    assert {"E1", "E2", "nu12", "nu21"} <= set(out) and out["n_contacts"] == 2000
    p = run_module("model", "--a2", "1.0", "--case", "isotropic", *MODEL_ARGS, "--scheme", "kinematic")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["E1"] == pytest.approx(closed_form("kinematic", DENSITY, 2 * R, KN, KT)["E"], rel=1e-6)


def test_module_bad_table_exits_2_with_one_line(contacts, tmp_path):
    path, _ = contacts
    text = path.read_text().splitlines()
    path.write_text("\n".join([text[0].replace("theta_a", "theta_x")] + text[1:]) + "\n")
    p = run_module("stats", "--contacts", str(path))
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1 and "missing column(s) theta_a" in p.stderr


def test_stats_and_model_in_process(contacts, capsys):
    path, _ = contacts
    assert main(["stats", "--contacts", str(path), "--bins", "12"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_contacts"] == 2000 and len(out["histograms"]["theta_a"]["density"]) == 12
    assert abs(out["phi_fit"]["phi"] - 0.5) < 3 * out["phi_fit"]["stderr"]
    for case in ("1", "2", "3"):
        assert main(["model", "--a2", "2.25", "--case", case, *MODEL_ARGS, "--scheme", "static"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["E2"] == pytest.approx(model(2.25, case, DENSITY, R, KN, KT, "static").E2, rel=1e-12)


@pytest.mark.parametrize("argv, message", [
    (["model", "--a2", "0.8", "--case", "1"], "--a2 must be >= 1"),
    (["model", "--a2", "2", "--case", "4"], "invalid choice"),
    (["model", "--a2", "6", "--case", "2"], "a2 must be < 5"),
    (["model", "--a2", "2", "--case", "1", "--n-theta", "2"], "--n-theta must be >= 4"),
])
def test_model_bad_arguments_exit_2(argv, message, capsys):
    argv = argv[:1] + argv[1:] + MODEL_ARGS + ["--scheme", "static"]
    with pytest.raises(SystemExit) as e:
        code = main(argv)
        raise SystemExit(code)
    assert e.value.code == 2
    assert message in capsys.readouterr().err


def test_predict_missing_sample_exit_2(contacts, capsys):
    path, _ = contacts
    path.with_suffix(".json").unlink()
    assert main(["predict", "--contacts", str(path), "--scheme", "kinematic"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: sample JSON") and err.count("\n") == 1
