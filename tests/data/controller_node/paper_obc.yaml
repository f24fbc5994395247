# sim/buses/paper_obc.yaml for the tests: the paper bus plus the controller's own node (40), with
# paths relative to this directory.
sync_period: 0.001
outer_ratio: 10
timeouts: {boot: 1000, sdo: 50, enable: 200, heartbeat: 100, heartbeat_consumer: 300}
buses:
  - name: can0
    interface: virtual
    bit_rate: 1000000
    fd: false
    nodes:
      - {id: 1, role: joint1, eds: ../../../sim/eds/cia402_drive.eds}
      - {id: 2, role: joint2, eds: ../../../sim/eds/cia402_drive.eds}
      - {id: 3, role: joint3, eds: ../../../sim/eds/cia402_drive.eds}
      - {id: 32, role: navigation, eds: ../../../sim/eds/navigation_node.eds}
      - {id: 40, role: controller, eds: ../../../sim/eds/freefloat_controller.eds}
