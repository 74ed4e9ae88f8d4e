<?xml version="1.0" encoding="UTF-8"?>
<!-- Loopback only: tests, CI, the demo, one-machine simulation.
     Unicast discovery on 127.0.0.1 with participant indices, no multicast (lo has
     none). Isolation between parallel runs: SAGE_DDS_DOMAIN + SAGE_DDS_TAG (the tag
     is also applied in code, see components/transport/participant.cc). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Loopback carries large UDP datagrams: fewer fragments per image. -->
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
      <Tag>${SAGE_DDS_TAG:-}</Tag>
    </Discovery>
    <Internal>
      <!-- The default (500 kB) is smaller than one 640x480 RGB image. -->
      <Watermarks><WhcHigh>4MB</WhcHigh></Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
