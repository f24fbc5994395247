# The paper robot's bus with the controller as a CANopen node of its own (node 40): an on-board
# computer on the same bus commands it by SDO or RPDO and reads its TPDO telemetry
# (firmware/app/include/ff/firmware/app/bus_node.hpp). Otherwise exactly sim/buses/paper.yaml.
sync_period: 0.001
outer_ratio: 10
timeouts: {boot: 1000, sdo: 50, enable: 200, heartbeat: 100, heartbeat_consumer: 300}
buses:
  - name: can0
    interface: virtual
    bit_rate: 1000000
    fd: false
    nodes:
      - {id: 1, role: joint1, eds: ../eds/cia402_drive.eds}
      - {id: 2, role: joint2, eds: ../eds/cia402_drive.eds}
      - {id: 3, role: joint3, eds: ../eds/cia402_drive.eds}
      - {id: 32, role: navigation, eds: ../eds/navigation_node.eds}
      - {id: 40, role: controller, eds: ../eds/freefloat_controller.eds, telemetry_every: 10}
