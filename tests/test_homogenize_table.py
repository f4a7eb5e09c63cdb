"""Contact tables: round trip, finding the sample JSON, clear errors on bad tables."""
import csv
import json
import shutil

import numpy as np
import pytest

from homogenize import (COLUMNS, ContactTableError, case_distribution, find_sample, predict,
                        read_contacts, synthetic_table, write_contacts)

R, KN, KT, DENSITY = 1e-3, 1.5e7, 1.0e7, 6.0e5


@pytest.fixture()
def written(tmp_path):
    tab = synthetic_table(case_distribution(2, 2.25), 300, R, DENSITY, KN, KT, np.random.default_rng(1))
    csv_path, json_path = write_contacts(tmp_path / "contacts.csv", tab)
    return tab, csv_path, json_path


def test_round_trip(written):
    tab, csv_path, json_path = written
    assert json_path == csv_path.with_suffix(".json")
    back = read_contacts(csv_path)
    for c in COLUMNS:
        np.testing.assert_array_equal(back[c], tab[c])
    assert back.sample["n_contacts"] == 300 and back.density == pytest.approx(DENSITY)
    for scheme in ("kinematic", "static"):
        assert predict(back, scheme, 0).E1 == predict(tab, scheme, 0).E1


def test_sample_json_is_found_by_stem_then_sample_json_then_explicit(written, tmp_path):
    _, csv_path, json_path = written
    assert find_sample(csv_path) == json_path
    moved = tmp_path / "sample.json"
    shutil.move(json_path, moved)
    assert find_sample(csv_path) == moved
    other = tmp_path / "elsewhere.json"
    shutil.move(moved, other)
    with pytest.raises(ContactTableError, match="--sample"):
        read_contacts(csv_path)
    assert read_contacts(csv_path, sample=other).sample_path == other


def rewrite(csv_path, edit):
    """Apply ``edit(header, rows)`` to a written table."""
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    header, body = edit(header, body)
    with open(csv_path, "w", newline="") as f:
        csv.writer(f).writerows([header] + body)


def set_cell(column, value, row=4):
    def edit(header, body):
        body[row][header.index(column)] = value
        return header, body
    return edit


@pytest.mark.parametrize("edit, message", [
    (lambda h, b: ([c for c in h if c != "theta_b"], [[x for c, x in zip(h, r) if c != "theta_b"] for r in b]),
     "missing column.*theta_b"),
    (set_cell("lx", "nan"), "'lx' has 1 NaN"),
    (set_cell("theta", "7.0"), r"'theta' out of range \[0, 2 pi\).*row 5"),
    (set_cell("theta_a", "1.6"), r"'theta_a' out of range \[-pi/2, pi/2\)"),
    (set_cell("theta_b", "-2"), r"'theta_b' out of range"),
    (set_cell("fn", "abc"), "'fn', row 5: not a number"),
    (set_cell("nx", "0.3"), "unit vector"),
    (set_cell("l", "1.0"), r"l disagrees"),
    (set_cell("fn", "-5"), "fn < 0"),
    (set_cell("n_sub", "0"), "n_sub"),
    (lambda h, b: (h, []), "zero contacts"),
    (lambda h, b: (h, b[:-1]), "n_contacts = 300 but the table has 299 rows"),
])
def test_bad_tables_get_clear_errors(written, edit, message):
    _, csv_path, _ = written
    rewrite(csv_path, edit)
    with pytest.raises(ContactTableError, match=message):
        read_contacts(csv_path)


def test_flipped_normal_is_refused(written):
    _, csv_path, _ = written

    def flip(header, body):
        for k in ("nx", "ny"):
            j = header.index(k)
            body[0][j] = repr(-float(body[0][j]))
        j = header.index("theta")
        body[0][j] = repr(float(np.mod(float(body[0][j]) + np.pi, 2 * np.pi)))
        return header, body
    rewrite(csv_path, flip)
    with pytest.raises(ContactTableError, match="from a to b"):
        read_contacts(csv_path)


@pytest.mark.parametrize("patch, message", [
    ({"kn": -1}, "'kn' must be"), ({"n_grains": 10}, "n_grains = 10"),
    ({"volume": None}, "'volume' must be"), ({"a2": 0.5}, "'a2' must be"),
    ({"case": 7}, "'case' must be"), ({"n_contacts": 2.5}, "'n_contacts' must be an integer"),
])
def test_bad_sample_json_is_refused(written, patch, message):
    _, csv_path, json_path = written
    good = json.loads(json_path.read_text())
    good.update(patch)
    json_path.write_text(json.dumps(good))
    with pytest.raises(ContactTableError, match=message):
        read_contacts(csv_path)


def test_missing_json_key_and_invalid_json(written):
    _, csv_path, json_path = written
    good = json.loads(json_path.read_text())
    del good["kt"]
    json_path.write_text(json.dumps(good))
    with pytest.raises(ContactTableError, match="missing key.*kt"):
        read_contacts(csv_path)
    json_path.write_text("{not json")
    with pytest.raises(ContactTableError, match="not valid JSON"):
        read_contacts(csv_path)
