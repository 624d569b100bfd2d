// SPDX-License-Identifier: GPL-3.0-or-later
//
// Flamenco 3 job type: render a .blend's frames with the RSM + VSM engine.
//
// Install: copy this file into the `scripts/` folder next to the `flamenco-manager`
// executable and restart the Manager; the job type is then called "rsm-vsm-render" (from
// the file name) and the Flamenco add-on in Blender offers it as "RSM + VSM Render".
//
// Like Flamenco's built-in "Simple Blender Render" it makes one task per chunk of frames,
// each running the `blender-render` command. What it adds is `-E RSM_VSM` after the blend
// file: a worker without the add-on then fails the task (Blender exits 1), where without
// `-E` Blender would render the frames with EEVEE and report success. It does not make a
// preview video (EXR frames are the usual output here).

const JOB_TYPE = {
    label: "RSM + VSM Render",
    description: "Render frames with the RSM + VSM engine (blender -E RSM_VSM)",
    settings: [
        // Chosen by the artist when submitting.
        { key: "frames", type: "string", required: true,
          eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
          evalInfo: { showLinkButton: true, description: "Scene frame range" },
          description: "Frames to render, e.g. '1-250', '7', '1-10, 20-30'" },
        { key: "chunk_size", type: "int32", default: 1, propargs: { min: 1, max: 1000 },
          visible: "submission",
          description: "Frames each task renders in one Blender start" },
        { key: "render_output_root", type: "string", subtype: "dir_path", required: true,
          visible: "submission",
          description: "Folder the job's frames go under (a sub-folder per job is added)" },
        { key: "add_path_components", type: "int32", required: true, default: 0,
          propargs: { min: 0, max: 32 }, visible: "submission",
          description: "How many folders of the blend file's path to repeat under the root" },
        { key: "render_output_path", type: "string", subtype: "file_path", editable: false,
          eval: "str(Path(abspath(settings.render_output_root), " +
                "last_n_dir_parts(settings.add_path_components), jobname, '{timestamp}', " +
                "'######'))",
          description: "Where the frames are saved; # signs become the frame number" },

        // Filled in from the blend file by the Flamenco add-on.
        { key: "blendfile", type: "string", required: true, visible: "web",
          description: "Blend file to render" },
        { key: "format", type: "string", required: true, visible: "web",
          eval: "C.scene.render.image_settings.file_format",
          description: "Image format of the frames (the scene's)" },
    ],
};

// Movie formats: one task per chunk cannot write a single movie file.
const MOVIE_FORMATS = new Set(["FFMPEG", "AVI_RAW", "AVI_JPEG"]);

function compileJob(job) {
    const settings = job.settings;
    if (MOVIE_FORMATS.has(settings.format)) {
        throw `RSM + VSM Render writes image files, not "${settings.format}"; ` +
              "set Output > File Format to OpenEXR or PNG";
    }
    const output = outputPath(job);
    settings.render_output_path = output;  // the job shows where its frames went

    for (const chunk of frameChunker(settings.frames, settings.chunk_size)) {
        const task = author.Task(`render-${chunk}`, "blender");
        task.addCommand(author.Command("blender-render", {
            exe: "{blender}",
            exeArgs: "{blenderArgs}",
            argsBefore: [],
            blendfile: settings.blendfile,
            args: [
                // Fails the task where the add-on is missing instead of rendering EEVEE.
                "-E", "RSM_VSM",
                "--render-output", output,
                "--render-format", settings.format,
                "--render-frame", blenderFrames(chunk),
            ],
        }));
        job.addTask(task);
    }
}

// render_output_path with its {timestamp} filled in from the job's creation time.
function outputPath(job) {
    const template = job.settings.render_output_path;
    if (!template) {
        throw "The job has no render_output_path setting";
    }
    return template.replace(/{timestamp}/g, formatTimestampLocal(job.created));
}

// frameChunker gives "1-5,8"; Blender's --render-frame takes "1..5,8". A minus right after
// a digit separates a range; any other is a sign.
function blenderFrames(chunk) {
    return chunk.replace(/(\d)-/g, "$1..");
}
