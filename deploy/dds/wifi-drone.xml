<?xml version="1.0" encoding="UTF-8"?>
<!-- Drone side of the drone <-> workstation Wi-Fi link (VOXL 2).
     Environment (deploy/systemd/*.env): SAGE_DDS_IFACE (e.g. wlan0),
     SAGE_DDS_PEER (the workstation's address). Untagged, so ROS 2 tools on the
     workstation see the streams; separate missions by SAGE_DDS_DOMAIN.
     Kernel: sysctl net.core.rmem_max=16777216 (see docs/operations.md). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="${SAGE_DDS_IFACE:-wlan0}"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- No IP fragmentation on Wi-Fi: one DDS fragment per Ethernet frame. -->
      <MaxMessageSize>1456B</MaxMessageSize>
      <FragmentSize>1344B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
        <Peer address="${SAGE_DDS_PEER:-127.0.0.1}"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="8MB"/>
      <Watermarks><WhcHigh>4MB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
