# The paper robot's bus: one classic 1 Mbit/s bus with the three joint drives (nodes 1..3) and the
# navigation node (32). A scenario without `bus:` runs on exactly this layout
# (default_bus_layout); the paper runs were recorded on it.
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
