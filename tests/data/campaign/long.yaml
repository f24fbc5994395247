# Runs far longer than a test's --timeout (400 s simulated, a few seconds of wall time each): what a
# hung run looks like to the campaign engine.
name: long
scenario: ../../../sim/scenarios/paper.yaml
modes: [torque]
duration: 400
