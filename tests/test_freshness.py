"""Freshness keyed on what the output depends on (spec, generator version, output version,
templates), and `generate --check --prune` / `--prune` for folders no given spec produces."""

from __future__ import annotations

import json
import shutil

import pytest

from conftest import EXAMPLES, GOLDEN_ROOT, run_cli


def _copy(tmp_path, name):
    out = tmp_path / "gen"
    shutil.copytree(GOLDEN_ROOT / name, out / name, ignore=shutil.ignore_patterns("__pycache__"))
    return out


def _tamper(folder, **changes):
    path = folder / "manifest.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    data.update(changes)
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")


def test_committed_manifests_record_what_they_depend_on():
    from gen.freshness import OUTPUT_VERSION, stale_reason, templates_hash
    from gen.spec import load_spec

    for spec_path in sorted(EXAMPLES.glob("*.yaml")):
        spec = load_spec(spec_path)
        data = json.loads((GOLDEN_ROOT / spec.name / "manifest.json").read_text(encoding="utf-8"))
        assert data["output_version"] == OUTPUT_VERSION
        assert data["templates_sha256"] == templates_hash(data["backends"])
        assert stale_reason(spec, GOLDEN_ROOT / spec.name) is None


def test_stale_reasons(tmp_path):
    from gen.fingerprint import OUTPUT_VERSION
    from gen.freshness import stale_reason
    from gen.spec import load_spec

    spec = load_spec(EXAMPLES / "chained_form.yaml")
    out = _copy(tmp_path, "chained_form")
    folder = out / "chained_form"
    assert stale_reason(spec, folder) is None
    for changes, reason in ((dict(templates_sha256="0" * 64), "templates changed since"),
                            (dict(output_version=0), f"output version changed (0 → {OUTPUT_VERSION})"),
                            (dict(generator_version="0.0.1"), "generator version changed (0.0.1 → "),
                            (dict(spec_sha256="0" * 64), "chained_form.yaml changed since")):
        shutil.rmtree(out)
        out = _copy(tmp_path, "chained_form")
        _tamper(folder, **changes)
        assert reason in stale_reason(spec, folder)
    assert stale_reason(spec, tmp_path / "nowhere") == f"{tmp_path / 'nowhere'} has no manifest.json"


def test_template_hash_covers_each_backend_and_its_files(tmp_path, monkeypatch):
    import gen.emit.render as render
    from gen.freshness import templates_hash

    for backend in ("numpy", "casadi"):
        (tmp_path / backend).mkdir()
        (tmp_path / backend / "module.py.j2").write_text(f"{backend}\n")
    monkeypatch.setattr(render, "templates_dir", lambda: tmp_path)
    both = templates_hash(["numpy", "casadi"])
    assert both == templates_hash(["casadi", "numpy"]) != templates_hash(["numpy"])
    (tmp_path / "numpy" / "module.py.j2").write_text("changed\n")
    assert templates_hash(["numpy", "casadi"]) != both


@pytest.mark.slow
@pytest.mark.parametrize("command", ["plan", "regrasp"])
def test_plan_and_regrasp_regenerate_when_the_templates_changed(tmp_path, command):
    name = "chained_form" if command == "plan" else "planar3r_regrasp"
    out = _copy(tmp_path, name)
    _tamper(out / name, templates_sha256="0" * 64)
    extra = (["--method", "ls", "--from", "0,0,0,0", "--to", "1,0.5,-0.5,0.3"] if command == "plan"
             else ["--samples", "16"])
    result = run_cli(command, EXAMPLES / f"{name}.yaml", *extra, "-o", out, "--out", tmp_path / "p.json")
    assert result.returncode in (0, 1), result.stderr  # (16 SKIP samples may find nothing feasible)
    assert f"templates changed since {out / name} was written: regenerating" in result.stderr
    assert f"generating {EXAMPLES / f'{name}.yaml'} → {out / name}/" in result.stderr
    assert json.loads((out / name / "manifest.json").read_text())["templates_sha256"] != "0" * 64
    # fresh now: silent, and -q is silent even when stale
    _tamper(out / name, templates_sha256="0" * 64)
    quiet = run_cli(command, EXAMPLES / f"{name}.yaml", *extra, "-o", out, "--out", tmp_path / "p.json", "-q")
    assert "regenerating" not in quiet.stderr and "generating" not in quiet.stderr
    again = run_cli(command, EXAMPLES / f"{name}.yaml", *extra, "-o", out, "--out", tmp_path / "p.json")
    assert "generating" not in again.stderr, again.stderr


def _stray_tree(tmp_path):
    out = _copy(tmp_path, "chained_form")
    shutil.copytree(GOLDEN_ROOT / "sphere_on_plane", out / "old_output")  # an nhgen output of no given spec
    (out / "mine").mkdir()
    (out / "mine" / "notes.txt").write_text("a user's own folder\n")
    return out


def test_check_prune_reports_outputs_no_spec_produces_and_writes_nothing(tmp_path):
    out = _stray_tree(tmp_path)
    result = run_cli("generate", EXAMPLES / "chained_form.yaml", "--check", "--prune", "-o", out)
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"{out / 'old_output'}: no given spec produces it; would be removed (--prune)" in result.stdout
    assert "mine" not in result.stdout and f"{out / 'mine'} is not an nhgen output" in result.stderr
    assert (out / "old_output").is_dir() and (out / "mine").is_dir()
    plain = run_cli("generate", EXAMPLES / "chained_form.yaml", "--check", "-o", out)
    assert plain.returncode == 0 and "old_output" not in plain.stdout  # without --prune: not looked at


def test_prune_removes_only_nhgen_outputs(tmp_path):
    out = _stray_tree(tmp_path)
    result = run_cli("generate", EXAMPLES / "chained_form.yaml", "--prune", "-q", "-o", out)
    assert result.returncode == 0, result.stderr
    assert f"removed {out / 'old_output'}" in result.stdout
    assert sorted(p.name for p in out.iterdir()) == ["chained_form", "mine"]
    check = run_cli("generate", EXAMPLES / "chained_form.yaml", "--check", "--prune", "-o", out)
    assert check.returncode == 0, check.stdout


def test_a_stale_folder_is_regenerated_with_the_backends_it_had(tmp_path):
    """A folder generated with the c backend keeps it when `plan` & co. regenerate it (the
    planners would otherwise fall back to numpy without a word after a spec edit)."""
    import cli
    from gen.freshness import ensure_fresh, recorded_backends
    from gen.spec import load_spec

    spec_path = tmp_path / "chained_form.yaml"
    shutil.copy(EXAMPLES / "chained_form.yaml", spec_path)
    assert cli.main(["generate", str(spec_path), "-o", str(tmp_path / "out"), "-q", "--backend", "numpy,c"]) == 0
    folder = tmp_path / "out" / "chained_form"
    assert recorded_backends(folder) == ("numpy", "c")
    spec_path.write_text(spec_path.read_text() + "\n# edited\n")
    ensure_fresh(load_spec(spec_path), spec_path, tmp_path / "out")
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["backends"] == ["numpy", "c"] and (folder / "c_kernels.py").is_file()
    assert recorded_backends(tmp_path / "nowhere") == ("numpy", "casadi")
