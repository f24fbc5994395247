# The paper robot with the controller as a CANopen node of its own (node 40) on a second bus, the
# platform bus, where the on-board computer commands it by SDO or RPDO and reads its TPDO telemetry
# (firmware/app/include/ff/firmware/app/bus_node.hpp, docs/controller-node.md). The arm bus is
# exactly sim/buses/paper.yaml's: in velocity input it runs at 79.9 % (worst-case stuffing, the
# 80 % budget), so the node and the on-board computer's traffic have no room there
# (`freefloat busload --bus-file sim/buses/paper_obc.yaml --joints 3`).
sync_period: 0.001
outer_ratio: 10
timeouts: {boot: 1000, sdo: 50, enable: 200, heartbeat: 100, heartbeat_consumer: 300}
buses:
  - name: platform
    interface: virtual
    bit_rate: 1000000
    fd: false
    nodes:
      - {id: 40, role: controller, eds: ../eds/freefloat_controller.eds, telemetry_every: 10}
  - name: arm
    interface: virtual
    bit_rate: 1000000
    fd: false
    nodes:
      - {id: 1, role: joint1, eds: ../eds/cia402_drive.eds}
      - {id: 2, role: joint2, eds: ../eds/cia402_drive.eds}
      - {id: 3, role: joint3, eds: ../eds/cia402_drive.eds}
      - {id: 32, role: navigation, eds: ../eds/navigation_node.eds}
