# The GitHub Action of tiltgain: check (or update) the committed look-up tables of a repository
# of vehicle files. docs/ci.md shows it in a workflow; tests/test_action.py runs its steps.
name: tiltgain tables
description: >-
  Check the committed gain-schedule tables of tilting-vehicle files with tiltgain (or update
  them), write the result to the job summary, and fail the job when a table is stale or
  differs.
author: tiltgain developers
branding:
  icon: check-circle
  color: blue

inputs:
  vehicles:
    description: >-
      Glob patterns of the vehicle files, separated by spaces or new lines (e.g.
      "vehicles/**/*.yaml"); each file's tables are TABLES/<name>/. Empty: every YAML file of
      the repository whose name has a folder in the tables folder.
    required: false
    default: ""
  tables:
    description: The folder of the committed tables, one subfolder per vehicle file.
    required: false
    default: tables
  mode:
    description: >-
      "check": fail the job when a table is stale, differs or is missing. "update": rewrite
      the tables in the workspace instead (commit them in a later step).
    required: false
    default: check
  version:
    description: >-
      The tiltgain to install: empty for this action's own version (the ref of `uses:`), a
      version such as 0.1.0 (from the package index), or any pip requirement such as
      "tiltgain @ git+https://github.com/OWNER/tiltgain@v0.1.0".
    required: false
    default: ""
  tolerance:
    description: >-
      "true": compare values with each column's tolerance instead of byte for byte (for
      tables written by another tiltgain version; docs/ci.md).
    required: false
    default: "false"
  python-version:
    description: The Python that actions/setup-python sets up; empty to use the runner's python3.
    required: false
    default: "3.11"

outputs:
  tiltgain:
    description: The path of the tiltgain executable installed.
    value: ${{ steps.install.outputs.tiltgain }}

runs:
  using: composite
  steps:
    - name: Set up Python
      if: inputs.python-version != ''
      uses: actions/setup-python@v5
      with:
        python-version: ${{ inputs.python-version }}

    - name: Install tiltgain
      id: install
      shell: bash
      env:
        TILTGAIN_VERSION: ${{ inputs.version }}
        ACTION_PATH: ${{ github.action_path }}
      run: |
        venv="${RUNNER_TEMP:-/tmp}/tiltgain-action"
        python3 -m venv "$venv"
        case "$TILTGAIN_VERSION" in
          "") spec="$ACTION_PATH" ;;                     # this action's own checkout
          [0-9]*) spec="tiltgain==$TILTGAIN_VERSION" ;;   # a version
          *) spec="$TILTGAIN_VERSION" ;;                  # a pip requirement
        esac
        PIP_DISABLE_PIP_VERSION_CHECK=1 "$venv/bin/python" -m pip install --quiet "$spec"
        "$venv/bin/tiltgain" --version
        echo "tiltgain=$venv/bin/tiltgain" >> "$GITHUB_OUTPUT"

    - name: Check the committed tables
      id: check
      shell: bash
      env:
        TILTGAIN: ${{ steps.install.outputs.tiltgain }}
        INPUT_VEHICLES: ${{ inputs.vehicles }}
        INPUT_TABLES: ${{ inputs.tables }}
        INPUT_MODE: ${{ inputs.mode }}
        INPUT_TOLERANCE: ${{ inputs.tolerance }}
      run: |
        args=(tables --tables "$INPUT_TABLES")
        set -f    # the patterns go to tiltgain as written (it expands **), not to the shell
        for pattern in $INPUT_VEHICLES; do args+=(--vehicles "$pattern"); done
        set +f
        case "$INPUT_MODE" in
          check) ;;
          update) args+=(--update) ;;
          *) echo "::error title=tiltgain tables::mode must be check or update, not '$INPUT_MODE'"
             exit 2 ;;
        esac
        case "$INPUT_TOLERANCE" in
          true) args+=(--tolerance) ;;
          false | "") ;;
          *) echo "::error title=tiltgain tables::tolerance must be true or false, not '$INPUT_TOLERANCE'"
             exit 2 ;;
        esac
        code=0
        "$TILTGAIN" "${args[@]}" --summary "${GITHUB_STEP_SUMMARY:-/dev/null}" || code=$?
        if [ "$code" -eq 1 ]; then
          echo "::error title=tiltgain tables::the committed tables do not match their vehicle files: the job summary and the log above say what changed and give the command that updates them"
        fi
        exit "$code"
