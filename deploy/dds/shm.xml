<?xml version="1.0" encoding="UTF-8"?>
<!-- Same-host shared memory through iceoryx (Debian package `iceoryx`): lowest
     latency for processes on one machine (p50 0.12-0.19 ms vs 0.6-1.3 ms over
     loopback for images). Start `iox-roudi` FIRST: without a running RouDi an
     SHM-enabled process hangs for 60 s and aborts. Large images need a RouDi
     config with >= 1 MiB chunks. Use together with localhost.xml:
       SAGE_DDS_CONFIG=file://.../localhost.xml,file://.../shm.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <SharedMemory>
      <Enable>true</Enable>
      <LogLevel>warn</LogLevel>
    </SharedMemory>
  </Domain>
</CycloneDDS>
