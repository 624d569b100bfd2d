"""The Open Job Description template (scripts/farm/openjd/template.yaml), run by `openjd`.

`openjd check` validates it; `openjd run` renders three frames of an animated scene (a chunk
of two, then one frame) on this machine, installing the built extension zip into the
session as a farm worker would, and the frames must be finite, not blank, and equal pixel for
pixel to an F12 render of the same frames in another process.

pip's bpy has no `blender` executable, so the tasks run scripts/farm/bpy_blender.py (a
stand-in on the bpy module that takes Blender's arguments). With BLENDER=/path/to/blender
(e.g. the Debian chroot of docs/farm.md, which must see /tmp at the same path) the same
test runs with that binary too. Needs `openjd` (openjd-cli, in requirements.txt).
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TEMPLATE = REPO / "scripts" / "farm" / "openjd" / "template.yaml"
STANDIN = REPO / "scripts" / "farm" / "bpy_blender.py"
FRAMES = (1, 2, 3)
TIMEOUT = 900


def _openjd() -> str:
    found = shutil.which("openjd") or shutil.which("openjd", path=str(Path(sys.executable).parent))
    if found is None:
        if os.environ.get("CI"):
            pytest.fail("openjd is missing: pip install -r requirements.txt (openjd-cli)")
        pytest.skip("openjd not installed (pip install openjd-cli)")
    return found


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "BLENDER_USER_RESOURCES")}
    env.update(extra)
    return env


def _run(args, env=None, cwd=None, check=True) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(a) for a in args], capture_output=True, text=True,
                          env=env or _env(), cwd=cwd, timeout=TIMEOUT)
    if check:
        assert proc.returncode == 0, f"{args}\n{proc.stdout[-4000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def extension_zip(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("farm_zip")
    proc = _run([sys.executable, REPO / "scripts" / "build_extension.py", "--platform",
                 "linux-x64", "--output-dir", out], cwd=REPO, check=False)
    if proc.returncode == 3:
        pytest.skip("PyPI unreachable and no cached wheels: " + proc.stderr.strip()[-300:])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return next(out.glob("rsm_vsm-*-linux_x64.zip"))


def _blenders():
    yield pytest.param("standin", id="bpy-standin")
    real = os.environ.get("BLENDER")
    yield pytest.param("binary", id="blender-binary", marks=pytest.mark.skipif(
        not (real and os.access(real, os.X_OK)), reason="set BLENDER to a Blender executable"))


@pytest.fixture(scope="module", params=list(_blenders()))
def blender(request, tmp_path_factory) -> str:
    if request.param == "binary":
        return os.environ["BLENDER"]
    wrapper = tmp_path_factory.mktemp("standin") / "blender"
    wrapper.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{STANDIN}" "$@"\n')
    wrapper.chmod(0o755)
    return str(wrapper)


# Run by the Blender under test with the add-on enabled, so it saves what an artist saves.
_BUILD = """
import bpy
s = bpy.context.scene
s.render.engine = 'RSM_VSM'
s.rsm_vsm.samples, s.rsm_vsm.shadow_map_size = 32, 256
r = s.render
r.resolution_x, r.resolution_y, r.resolution_percentage = 48, 36, 100
r.image_settings.file_format, r.image_settings.color_depth = 'OPEN_EXR', '32'
s.frame_start, s.frame_end = 1, 3
cube = bpy.data.objects['Cube']
for frame, x in ((1, -0.6), (3, 0.8)):
    cube.location.x = x
    cube.keyframe_insert('location', frame=frame)
bpy.ops.wm.save_as_mainfile(filepath={blend!r})
"""

# F12 (render, then Image > Save As) of each frame, compared with the farm's frame.
_F12 = """
import bpy, json
import numpy as np
scene, out = bpy.context.scene, {{}}
def pixels(path):
    return np.array(bpy.data.images.load(path).pixels[:], np.float64).reshape(-1, 4)
for f in {frames!r}:
    scene.frame_set(f)
    bpy.ops.render.render()
    f12 = {f12!r} % f
    bpy.data.images['Render Result'].save_render(f12)
    a, b = pixels({farm!r} % f), pixels(f12)
    lum = a[:, :3].sum(axis=1)
    out[f] = dict(finite=bool(np.isfinite(a).all()), spread=float(lum.max() - lum.min()),
                  max_diff=float(np.abs(a - b).max()), shape=[len(a), len(b)],
                  mean=float(lum.mean()))
print('RESULT ' + json.dumps(out))
"""


@pytest.fixture(scope="module")
def farm_render(blender, extension_zip, tmp_path_factory):
    """Artist: install the add-on, save an animated scene. Farm: `openjd run` the template
    with the zip as ExtensionZip and a worker user folder that has no add-on."""
    tmp = tmp_path_factory.mktemp("farm")
    artist = _env(BLENDER_USER_RESOURCES=str(tmp / "artist"), HOME=str(tmp / "home"))
    (tmp / "home").mkdir()
    _run([blender, "--command", "extension", "install-file", "-r", "user_default", "-e",
          extension_zip], env=artist, cwd=tmp)
    blend = tmp / "shot.blend"
    _run([blender, "-b", "--python-exit-code", "1", "--python-expr",
          _BUILD.format(blend=str(blend))], env=artist, cwd=tmp)
    worker = _env(BLENDER_USER_RESOURCES=str(tmp / "worker"), HOME=str(tmp / "home"))
    proc = _run([_openjd(), "run", TEMPLATE, "-p", f"BlendFile={blend}", "-p", "Frames=1-3",
                 "-p", "ChunkSize=2", "-p", f"OutputDir={tmp / 'out'}",
                 "-p", f"BlenderExecutable={blender}", "-p", f"ExtensionZip={extension_zip}"],
                env=worker, cwd=tmp)
    return tmp, blend, artist, proc.stdout


def test_template_passes_openjd_check():
    proc = _run([_openjd(), "check", TEMPLATE])
    assert "passes validation" in proc.stdout, proc.stdout


# Records its arguments and exits with FAIL_AT's status at that frame's task (else 0).
_FAKE_BLENDER = """#!{python}
import json, os, sys
with open({log!r}, "a") as f:
    f.write(json.dumps(sys.argv[1:]) + "\\n")
sys.exit(3 if os.environ.get("FAIL_AT", "") in sys.argv[1:] else 0)
"""


def _fake_run(tmp_path, frames, chunk, fail_at=""):
    fake, log = tmp_path / "blender", tmp_path / "calls.jsonl"
    fake.write_text(_FAKE_BLENDER.format(python=sys.executable, log=str(log)))
    fake.chmod(0o755)
    proc = _run([_openjd(), "run", TEMPLATE, "-p", "BlendFile=/shots/a b.blend",
                 "-p", f"Frames={frames}", "-p", f"ChunkSize={chunk}",
                 "-p", f"OutputDir={tmp_path / 'out'}", "-p", f"BlenderExecutable={fake}"],
                env=_env(FAIL_AT=fail_at), cwd=tmp_path, check=False)
    calls = [json.loads(ln) for ln in log.read_text().splitlines()] if log.exists() else []
    return proc, calls


def test_template_runs_one_blender_per_chunk(tmp_path):
    """Frames 1-5 in chunks of two: `-s 1 -e 2 -a`, `-s 3 -e 4 -a`, then `-f 5`, each with
    the blend file first, `-E RSM_VSM` and the output before the frames (Blender's order)."""
    proc, calls = _fake_run(tmp_path, "1-5", 2)
    assert proc.returncode == 0, proc.stdout[-3000:]
    head = ["-b", "/shots/a b.blend", "-E", "RSM_VSM", "-o", f"{tmp_path}/out/frame_####",
            "-F", "OPEN_EXR"]
    assert calls == [head + ["-s", "1", "-e", "2", "-a"], head + ["-s", "3", "-e", "4", "-a"],
                     head + ["-f", "5"]], calls
    (tmp_path / "negative").mkdir()
    proc, calls = _fake_run(tmp_path / "negative", "-3--2", 1)
    assert [c[-2:] for c in calls] == [["-f", "-3"], ["-f", "-2"]], calls


def test_task_fails_when_blender_fails(tmp_path):
    """Blender's non-zero exit fails the task, and the job stops there."""
    proc, calls = _fake_run(tmp_path, "1-3", 1, fail_at="2")
    assert proc.returncode != 0, proc.stdout[-3000:]
    assert "exited with code: 3" in proc.stdout, proc.stdout[-3000:]
    assert [c[-1] for c in calls] == ["1", "2"], calls


def test_openjd_run_renders_frames_like_f12(farm_render, blender):
    tmp, blend, artist, log = farm_render
    # One task ran -s 1 -e 2 -a (a chunk), the other -f 3; both reported Blender's lines.
    assert "-E RSM_VSM -o " in log and "-F OPEN_EXR -s 1 -e 2 -a" in log, log[-3000:]
    assert "-F OPEN_EXR -f 3" in log, log[-3000:]
    assert log.count("Saved: '") == 3 and log.count("Time: ") >= 3, log[-3000:]
    farm = tmp / "out" / "frame_%04d.exr"
    assert sorted(p.name for p in (tmp / "out").iterdir()) == [
        f"frame_{f:04d}.exr" for f in FRAMES]
    proc = _run([blender, "-b", blend, "-E", "RSM_VSM", "--python-exit-code", "1",
                 "--python-expr", _F12.format(
        frames=FRAMES, f12=str(tmp / "f12_%04d.exr"), farm=str(farm))], env=artist, cwd=tmp)
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT "))
    result = {int(k): v for k, v in json.loads(line[len("RESULT "):]).items()}
    assert sorted(result) == list(FRAMES), proc.stdout[-3000:]
    for f, r in result.items():
        assert r["shape"] == [48 * 36] * 2, (f, r)
        assert r["finite"] and r["spread"] > 0.1, (f, r)  # lit cube, floor-less dark world
        assert r["max_diff"] == 0.0, (f, r)  # the farm's frame is the F12 frame, bit for bit
    # The animation was honoured: the cube moved between frames 1 and 3.
    assert result[1]["mean"] != result[3]["mean"], result


def test_task_fails_without_the_addon(blender, tmp_path):
    """A worker without the add-on and no ExtensionZip: the task fails (exit 1 from
    `-E RSM_VSM`) instead of rendering with EEVEE, and `openjd run` reports the failure."""
    blend = tmp_path / "plain.blend"
    env = _env(BLENDER_USER_RESOURCES=str(tmp_path / "bare"), HOME=str(tmp_path))
    _run([blender, "-b", "--factory-startup", "--python-expr",
          f"import bpy; bpy.ops.wm.save_as_mainfile(filepath={str(blend)!r})"], env=env,
         cwd=tmp_path)
    proc = _run([_openjd(), "run", TEMPLATE, "-p", f"BlendFile={blend}", "-p", "Frames=1",
                 "-p", f"OutputDir={tmp_path / 'out'}", "-p", f"BlenderExecutable={blender}"],
                env=env, cwd=tmp_path, check=False)
    assert proc.returncode != 0, proc.stdout[-3000:]
    assert "engine not found 'RSM_VSM'" in proc.stdout + proc.stderr, proc.stdout[-3000:]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_a_failed_frame_exits_1_and_saves_nothing(blender, extension_zip, tmp_path):
    """The engine's error (a camera scaled to zero) fails `-f`: exit 1, one `Error:` line, no
    image; the stand-in does what Blender does."""
    env = _env(BLENDER_USER_RESOURCES=str(tmp_path / "user"), HOME=str(tmp_path))
    _run([blender, "--command", "extension", "install-file", "-r", "user_default", "-e",
          extension_zip], env=env, cwd=tmp_path)
    blend = tmp_path / "bad.blend"
    _run([blender, "-b", "--python-exit-code", "1", "--python-expr",
          "import bpy; s = bpy.context.scene; s.render.engine = 'RSM_VSM'; "
          "s.render.resolution_x, s.render.resolution_y = 32, 24; "
          "bpy.data.objects['Camera'].scale = (0, 0, 0); "
          f"bpy.ops.wm.save_as_mainfile(filepath={str(blend)!r})"], env=env, cwd=tmp_path)
    proc = _run([blender, "-b", blend, "-E", "RSM_VSM", "-o", tmp_path / "out" / "f_####",
                 "-f", "1"], env=env, cwd=tmp_path, check=False)
    assert proc.returncode == 1, proc.stdout[-3000:]
    errors = [ln for ln in proc.stdout.splitlines() if ln.startswith("Error:")]
    assert len(errors) == 1 and "Camera 'Camera'" in errors[0], proc.stdout[-3000:]
    assert not (tmp_path / "out").exists()
