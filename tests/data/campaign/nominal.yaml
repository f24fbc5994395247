# The campaign machinery on the nominal paper run, 2 s, torque input: no parameter is dispersed.
name: nominal
scenario: ../../../sim/scenarios/paper.yaml
modes: [torque]
duration: 2
