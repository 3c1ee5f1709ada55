"""`robogpt sim replay` over a file, a folder, a .tar.zst and a corrupt file."""

import io
import json
import tarfile

import typer
import zstandard
from robogpt_cli.commands.sim import app as sim_app
from robogpt_shared.alfred import load_split
from typer.testing import CliRunner

root = typer.Typer()
root.add_typer(sim_app, name="sim")


def _write_trajs(tmp_path, n=3):
    rows = list(load_split("valid_seen").values())[:n]
    folder = tmp_path / "trajs"
    for i, row in enumerate(rows):
        (folder / f"t{i}").mkdir(parents=True)
        (folder / f"t{i}" / "traj_data.json").write_text(json.dumps(row))
    return folder, rows


def test_replay_folder_and_corrupt_file_json(tmp_path):
    folder, _rows = _write_trajs(tmp_path)
    (folder / "bad").mkdir()
    (folder / "bad" / "traj_data.json").write_text('{"scene": ')
    r = CliRunner().invoke(root, ["sim", "replay", str(folder), "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["summary"]["total"] == 4 and out["summary"]["success"] == 3
    assert out["summary"]["by_failure_cause"] == {"corrupt_file: not JSON": 1}
    assert {x["name"].split("/")[-2] for x in out["results"]} == {"t0", "t1", "t2", "bad"}


def test_replay_tar_zst_and_single_file(tmp_path):
    folder, _rows = _write_trajs(tmp_path, 2)
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        for p in sorted(folder.rglob("traj_data.json")):
            tar.add(p, arcname=f"json/{p.parent.name}/traj_data.json")
    archive = tmp_path / "trajs.tar.zst"
    archive.write_bytes(zstandard.ZstdCompressor().compress(buf.getvalue()))
    one = folder / "t0" / "traj_data.json"
    r = CliRunner().invoke(root, ["sim", "replay", str(archive), str(one), "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["summary"] == {"total": 3, "success": 3, "success_rate": 1.0, "by_failure_cause": {}}
    assert out["per_input"][str(archive)]["total"] == 2


def test_replay_missing_path(tmp_path):
    r = CliRunner().invoke(root, ["sim", "replay", str(tmp_path / "nope.json")])
    assert r.exit_code == 2


def test_topdown_command(tmp_path):
    traj_id = next(iter(load_split("valid_seen")))
    out = tmp_path / "scene.png"
    r = CliRunner().invoke(root, ["sim", "topdown", traj_id, "--out", str(out), "--replay"])
    assert r.exit_code == 0, r.output
    assert out.read_bytes().startswith(b"\x89PNG") and "goal 1.00" in r.output


def test_replay_a_shipped_split_by_name_and_refuse_an_unknown_one():
    r = CliRunner().invoke(root, ["sim", "replay", "--split", "unseen_test", "--json"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)["summary"]
    assert summary["total"] == len(load_split("unseen_test")) and summary["success_rate"] >= 0.95
    r = CliRunner().invoke(root, ["sim", "replay", "--split", "unseen"])
    assert r.exit_code == 2 and "unknown: unseen" in r.output
