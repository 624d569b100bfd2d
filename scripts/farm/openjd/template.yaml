# SPDX-License-Identifier: GPL-3.0-or-later
# Open Job Description job template (what AWS Deadline Cloud runs): render a .blend's frames
# with the RSM + VSM engine, one task per chunk of frames, as OpenEXR. This folder is a job
# bundle: `openjd run scripts/farm/openjd/template.yaml -p BlendFile=...` runs it on this
# machine, `deadline bundle submit scripts/farm/openjd -p BlendFile=...` sends it to a queue
# (docs/farm.md). The tasks run bash: Linux or macOS workers.
specificationVersion: 'jobtemplate-2023-09'
extensions:
  - TASK_CHUNKING
name: RSM + VSM render
description: >
  Renders the frames of a .blend with `blender -b FILE -E RSM_VSM -o OUT -F OPEN_EXR`
  (-f N for one frame, -s/-e/-a for a chunk). A task fails when Blender exits non-zero,
  e.g. when the RSM + VSM add-on is not installed on the worker.

parameterDefinitions:
  - name: BlendFile
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: The .blend to render (textures packed or referenced by relative paths).
    userInterface:
      control: CHOOSE_INPUT_FILE
      label: Blend file
      fileFilters:
        - label: Blender files
          patterns: ['*.blend']
  - name: Frames
    type: STRING
    default: '1-250'
    minLength: 1
    description: >
      Frames to render, as an Open Job Description range expression: 1-250, 1,5,10-20.
    userInterface:
      label: Frames
  - name: ChunkSize
    type: INT
    default: 1
    minValue: 1
    maxValue: 150
    description: Frames rendered by one task (one Blender start).
    userInterface:
      label: Frames per task
  - name: OutputDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    default: './output'
    description: Folder the frames are written to.
    userInterface:
      control: CHOOSE_DIRECTORY
      label: Output folder
  - name: OutputPattern
    type: STRING
    default: 'frame_####'
    minLength: 1
    description: >
      File name of each frame in the output folder: Blender puts the frame number in place
      of the # signs and adds .exr.
    userInterface:
      label: Output file name
  - name: BlenderExecutable
    type: STRING
    default: 'blender'
    minLength: 1
    description: The Blender executable on the workers, a name on PATH or a full path.
    userInterface:
      label: Blender executable
  - name: ExtensionZip
    type: PATH
    objectType: FILE
    dataFlow: IN
    default: ''
    description: >
      Optional: the RSM + VSM extension zip (rsm_vsm-VERSION-PLATFORM.zip). Given, each
      session installs it into a Blender user folder of its own, so workers need nothing
      installed; empty, the add-on installed on the workers is used.
    userInterface:
      control: CHOOSE_INPUT_FILE
      label: RSM + VSM extension zip (optional)
      fileFilters:
        - label: Extension zips
          patterns: ['*.zip']

steps:
  - name: Render
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: CHUNK[INT]
          range: '{{Param.Frames}}'
          chunks:
            defaultTaskCount: '{{Param.ChunkSize}}'
            rangeConstraint: CONTIGUOUS
    stepEnvironments:
      - name: RsmVsmExtension
        description: Installs ExtensionZip (when given) for this session's Blender.
        script:
          actions:
            onEnter:
              command: bash
              args: ['{{Env.File.Install}}', '{{Param.BlenderExecutable}}',
                     '{{Param.ExtensionZip}}', '{{Session.WorkingDirectory}}']
          embeddedFiles:
            - name: Install
              type: TEXT
              data: |
                set -euo pipefail
                blender=$1 zip=$2 session=$3
                if [ -z "$zip" ]; then
                    echo "No ExtensionZip: using the RSM + VSM add-on installed on this worker"
                    exit 0
                fi
                user="$session/blender_user"
                mkdir -p "$user"
                export BLENDER_USER_RESOURCES="$user"
                "$blender" --command extension install-file -r user_default -e "$zip"
                # Later actions of the session (the tasks) see this variable.
                echo "openjd_env: BLENDER_USER_RESOURCES=$user"
    script:
      actions:
        onRun:
          command: bash
          args: ['{{Task.File.Render}}', '{{Param.BlenderExecutable}}', '{{Param.BlendFile}}',
                 '{{Param.OutputDir}}/{{Param.OutputPattern}}', '{{Task.Param.Frame}}']
      embeddedFiles:
        - name: Render
          type: TEXT
          data: |
            set -euo pipefail
            blender=$1 blend=$2 output=$3 frames=$4
            # (No two closing braces in a row here: they end an OpenJD format string.)
            # A contiguous chunk arrives as "A-B" (or "A"); frames may be negative.
            if [[ $frames =~ ^(-?[0-9]+)(-(-?[0-9]+))?$ ]]; then
                first=${BASH_REMATCH[1]} last=${BASH_REMATCH[3]}
                [ -n "$last" ] || last=$first
            else
                echo "Frames '$frames' are not a contiguous range A-B" >&2
                exit 2
            fi
            if [ "$first" = "$last" ]; then
                range=(-f "$first")
            else
                range=(-s "$first" -e "$last" -a)
            fi
            mkdir -p "$(dirname "$output")"
            set -x
            # -E RSM_VSM exits 1 when the add-on is missing (instead of rendering with
            # EEVEE); exec hands Blender's exit status to the task.
            exec "$blender" -b "$blend" -E RSM_VSM -o "$output" -F OPEN_EXR "${range[@]}"
