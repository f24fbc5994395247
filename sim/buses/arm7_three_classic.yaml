# The 7-joint arm on three classic 1 Mbit/s buses, as a two- or three-channel board carries it:
# one bus cannot carry seven joints at 1 kHz (`freefloat busload --joints 7`: 3 fit with the
# navigation node). Joints 1-2 and the navigation node on can0, joints 3-5 on can1, joints 6-7 on
# can2; node-ids stay joint i = node i. Each bus has its own SYNC at the same 1 ms tick.
# Over SocketCAN the interfaces are vcan0..vcan2.
sync_period: 0.001
outer_ratio: 10
timeouts: {boot: 1000, sdo: 50, enable: 200, heartbeat: 100, heartbeat_consumer: 300}
buses:
  - name: can0
    interface: vcan0
    bit_rate: 1000000
    nodes:
      - {id: 1, role: joint1, eds: ../eds/cia402_drive.eds}
      - {id: 2, role: joint2, eds: ../eds/cia402_drive.eds}
      - {id: 32, role: navigation, eds: ../eds/navigation_node.eds}
  - name: can1
    interface: vcan1
    bit_rate: 1000000
    nodes:
      - {id: 3, role: joint3, eds: ../eds/cia402_drive.eds}
      - {id: 4, role: joint4, eds: ../eds/cia402_drive.eds}
      - {id: 5, role: joint5, eds: ../eds/cia402_drive.eds}
  - name: can2
    interface: vcan2
    bit_rate: 1000000
    nodes:
      - {id: 6, role: joint6, eds: ../eds/cia402_drive.eds}
      - {id: 7, role: joint7, eds: ../eds/cia402_drive.eds}
