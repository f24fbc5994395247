# A YAML file handed to the URDF loader.
name: not_a_robot
links: [a, b, c]
