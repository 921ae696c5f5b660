# pre-commit hooks of phasescrew, for repositories of robot descriptions (docs/robot-descriptions.md).
# In the robot-description repository's .pre-commit-config.yaml:
#   - repo: <this repository's URL>
#     rev: <a tag>
#     hooks: [{id: phasescrew-validate}]
- id: phasescrew-validate
  name: phasescrew validate (robot dynamics against Pinocchio)
  description: Loads each URDF and robot xacro file a commit changes and checks phasescrew's dynamics of it against Pinocchio's.
  entry: phasescrew validate --hook --samples 100
  language: python
  additional_dependencies: ["xacro>=2.0"]
  files: \.(urdf|xacro)$
  types: [file]
  pass_filenames: true
  require_serial: true
