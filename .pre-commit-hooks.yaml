# The pre-commit hook of tiltgain: the committed look-up tables still match their vehicle files.
# In a repository's .pre-commit-config.yaml (docs/ci.md):
#
#   - repo: https://github.com/OWNER/tiltgain
#     rev: v0.1.0
#     hooks:
#       - id: tiltgain-check
#         args: [--tables, tables, --vehicles, "vehicles/**/*.yaml"]   # optional
#
# It runs `tiltgain tables [--tables DIR] [--vehicles GLOB] CHANGED_FILES...`: only the vehicle
# files a commit touches (the file, a file of its extends: chain, a file of its tables folder)
# are checked, byte for byte; a failure says what changed and the command that updates.
- id: tiltgain-check
  name: tiltgain tables
  description: Check that the committed look-up tables match their vehicle files (tiltgain tables).
  entry: tiltgain tables
  language: python
  files: \.(ya?ml|csv|json|h|c|dcm|cdfx|a2l)$
  require_serial: true
  minimum_pre_commit_version: "2.9.0"
