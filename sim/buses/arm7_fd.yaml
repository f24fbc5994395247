# The 7-joint arm on one CAN FD bus, 1 Mbit/s arbitration and 5 Mbit/s data phase with bit-rate
# switch (as OpenArm runs its drives). The cyclic frames (SYNC and PDOs) are FD frames; NMT, SDO,
# heartbeat and EMCY stay classic frames (see README, "CAN FD").
sync_period: 0.001
outer_ratio: 10
timeouts: {boot: 1000, sdo: 50, enable: 200, heartbeat: 100, heartbeat_consumer: 300}
buses:
  - name: canfd0
    interface: vcan0
    bit_rate: 1000000
    fd: true
    data_bit_rate: 5000000
    nodes:
      - {id: 1, role: joint1, eds: ../eds/cia402_drive.eds}
      - {id: 2, role: joint2, eds: ../eds/cia402_drive.eds}
      - {id: 3, role: joint3, eds: ../eds/cia402_drive.eds}
      - {id: 4, role: joint4, eds: ../eds/cia402_drive.eds}
      - {id: 5, role: joint5, eds: ../eds/cia402_drive.eds}
      - {id: 6, role: joint6, eds: ../eds/cia402_drive.eds}
      - {id: 7, role: joint7, eds: ../eds/cia402_drive.eds}
      - {id: 32, role: navigation, eds: ../eds/navigation_node.eds}
