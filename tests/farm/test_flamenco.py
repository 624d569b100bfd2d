"""The Flamenco 3 job type (scripts/farm/flamenco/rsm_vsm_render.js), compiled under Node.

No Flamenco Manager runs here. The Manager runs job types in goja (strict mode) with globals
its documentation and job-compiler sources name: `author.Task(name, type)` /
`author.Command(name, parameters)`, `task.addCommand`, `job.addTask`, `job.settings`,
`job.created`, `frameChunker(frames, chunkSize)`, `formatTimestampLocal(time)`, `path`,
`print`. The harness below gives the script a recording version of each (frameChunker with
the Manager's semantics: sorted unique frames, chunks of chunkSize written "a-b", two
consecutive frames as "a,b"), calls `compileJob`, and the tests check the `blender-render`
commands it authored. That is the extent of the check: that the Manager loads it and a
Worker runs it is not tested here.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
JOB_TYPE = REPO / "scripts" / "farm" / "flamenco" / "rsm_vsm_render.js"

_HARNESS = r"""
"use strict";
const fs = require("fs"), vm = require("vm"), posix = require("path").posix;
const [script, jobJson] = process.argv.slice(2);
const prints = [];

function explode(range) {  // the Manager's frame range parsing ("1-3,7", "1..3")
    const frames = new Set();
    for (const part of range.replaceAll("..", "-").split(",")) {
        const ends = part.split("-").map(s => s.trim());
        if (ends.length > 2 || ends.some(s => !/^\d+$/.test(s))) {
            throw new Error(`invalid range "${range}": ${part}`);
        }
        const [a, b] = [Number(ends[0]), Number(ends[ends.length - 1])];
        for (let f = a; f <= b; f++) frames.add(f);
    }
    return [...frames].sort((x, y) => x - y);
}

function merge(frames) {  // consecutive runs as "a-b"; a run of two as "a,b"
    const out = [];
    let start = frames[0], prev = frames[0];
    const flush = () => {
        if (start === prev) out.push(`${start}`);
        else if (start + 1 === prev) out.push(`${start}`, `${prev}`);
        else out.push(`${start}-${prev}`);
    };
    for (const f of frames.slice(1)) {
        if (f > prev + 1) { flush(); start = f; }
        prev = f;
    }
    flush();
    return out.join(",");
}

function frameChunker(range, size) {
    if (!String(range).trim()) throw new Error("empty range");
    if (!(size >= 1)) throw new Error(`invalid chunk size, must be positive number: ${size}`);
    const frames = explode(String(range).trim());
    const chunks = [];
    for (let i = 0; i < frames.length; i += size) chunks.push(merge(frames.slice(i, i + size)));
    return chunks;
}

const pad = n => String(n).padStart(2, "0");
const globals = {
    print: (...args) => prints.push(args.map(String).join(" ")),
    alert: (...args) => prints.push(args.map(String).join(" ")),
    frameChunker,
    formatTimestampLocal: t => `${t.getFullYear()}-${pad(t.getMonth() + 1)}-` +
        `${pad(t.getDate())}_${pad(t.getHours())}${pad(t.getMinutes())}${pad(t.getSeconds())}`,
    author: {
        Task(name, type) {
            if (!String(name).trim() || !String(type).trim()) {
                throw new Error("author.Task(name, type): name and type are required");
            }
            return { name, type, commands: [], dependencies: [],
                     addCommand(c) { this.commands.push(c); },
                     addDependency(t) { this.dependencies.push(t.name); } };
        },
        Command: (name, parameters, totalStepCount = 0) => ({ name, parameters, totalStepCount }),
    },
    path: {
        join: (...parts) => posix.join(...parts.map(p => p.replaceAll("\\", "/"))),
        dirname: p => posix.dirname(p.replaceAll("\\", "/")),
        basename: p => posix.basename(p.replaceAll("\\", "/")),
        stem: p => posix.parse(p.replaceAll("\\", "/")).name,
    },
};
const context = vm.createContext(globals);
vm.runInContext('"use strict";\n' + fs.readFileSync(script, "utf8"), context, { filename: script });
const spec = JSON.parse(jobJson);
const job = { name: spec.name, settings: spec.settings, created: new Date(spec.created),
              tasks: [], addTask(t) { this.tasks.push(t); } };
let error = null;
try {
    vm.runInContext("compileJob", context)(job);
} catch (e) {
    error = String(e);
}
const jobType = vm.runInContext("JOB_TYPE", context);
console.log(JSON.stringify({ jobType, tasks: job.tasks, settings: job.settings, error, prints }));
"""

SETTINGS = {
    "blendfile": "/shared/shots/sh010/sh010_light.blend",
    "frames": "1-5",
    "chunk_size": 2,
    "format": "OPEN_EXR",
    "render_output_root": "/shared/render",
    "add_path_components": 0,
    "render_output_path": "/shared/render/sh010/{timestamp}/######",
}


def _node() -> str:
    node = shutil.which("node") or shutil.which("nodejs")
    if node is None:
        if os.environ.get("CI"):
            pytest.fail("node is missing (.ci/run installs nodejs)")
        pytest.skip("node not installed")
    return node


def compile_job(tmp_path, **overrides) -> dict:
    harness = tmp_path / "harness.js"
    harness.write_text(_HARNESS)
    job = {"name": "sh010", "settings": {**SETTINGS, **overrides},
           "created": "2026-03-04T05:06:07"}  # no zone: local time, as the Manager formats
    proc = subprocess.run([_node(), str(harness), str(JOB_TYPE), json.dumps(job)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(proc.stdout)


def _args(task) -> list:
    (command,) = task["commands"]
    assert command["name"] == "blender-render", command
    params = command["parameters"]
    assert (params["exe"], params["exeArgs"], params["argsBefore"]) == (
        "{blender}", "{blenderArgs}", []), params
    assert params["blendfile"] == SETTINGS["blendfile"], params
    return params["args"]


def test_chunks_become_blender_render_tasks_with_engine(tmp_path):
    out = compile_job(tmp_path)
    assert out["error"] is None, out
    output = "/shared/render/sh010/2026-03-04_050607/######"
    assert out["settings"]["render_output_path"] == output  # the job shows the real path
    assert [(t["name"], t["type"]) for t in out["tasks"]] == [
        ("render-1,2", "blender"), ("render-3,4", "blender"), ("render-5", "blender")]
    for task, frames in zip(out["tasks"], ("1,2", "3,4", "5")):
        assert _args(task) == ["-E", "RSM_VSM", "--render-output", output,
                               "--render-format", "OPEN_EXR", "--render-frame", frames]


def test_ranges_use_blender_notation(tmp_path):
    out = compile_job(tmp_path, frames="1-10, 20-22, 30", chunk_size=4)
    assert out["error"] is None, out
    frames = [_args(t)[-1] for t in out["tasks"]]
    assert frames == ["1..4", "5..8", "9,10,20,21", "22,30"], frames


def test_one_task_for_a_whole_range(tmp_path):
    out = compile_job(tmp_path, frames="1-250", chunk_size=1000)
    assert [_args(t)[-1] for t in out["tasks"]] == ["1..250"]


@pytest.mark.parametrize("overrides, message", [
    ({"format": "FFMPEG"}, "writes image files"),
    ({"chunk_size": 0}, "chunk size"),
    ({"frames": "1-x"}, "invalid range"),
    ({"render_output_path": ""}, "render_output_path"),
])
def test_bad_jobs_are_refused(tmp_path, overrides, message):
    out = compile_job(tmp_path, **overrides)
    assert out["error"] is not None and message in out["error"], out
    assert out["tasks"] == []


def test_job_type_settings_follow_flamenco_schema(tmp_path):
    """JOB_TYPE as the Manager reads it (AvailableJobSetting): known types, subtypes and
    visibilities; the settings the submission needs are there."""
    job_type = compile_job(tmp_path)["jobType"]
    assert job_type["label"] == "RSM + VSM Render"
    settings = {s["key"]: s for s in job_type["settings"]}
    assert {"frames", "chunk_size", "render_output_root", "render_output_path", "blendfile",
            "format"} <= set(settings)
    for s in settings.values():
        assert s["type"] in {"string", "int32", "float", "bool"}, s
        assert s.get("subtype", "dir_path") in {"dir_path", "file_path", "hashed_file_path"}, s
        assert s.get("visible", "visible") in {"visible", "hidden", "submission", "web"}, s
    assert settings["chunk_size"]["type"] == "int32" and settings["chunk_size"]["default"] == 1
    assert settings["frames"]["required"] and "frame_start" in settings["frames"]["eval"]
