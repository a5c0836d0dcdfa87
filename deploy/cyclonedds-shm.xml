<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS 0.10 configuration for a planner on the SAME machine as canopyd
  that receives over iceoryx shared memory: cyclonedds-loopback.xml plus
  <SharedMemory>. Discovery and the topics that do not qualify (health,
  the ROS 2 types) still go over loopback. See docs/dds.md "Shared memory".
  Use with:  export CYCLONEDDS_URI=file:///path/to/cyclonedds-shm.xml
  iox-roudi MUST be running first (deploy/canopy-roudi.sh): with this file,
  creating a participant blocks until RouDi appears. canopyd itself does not
  need this file: dds.shared_memory = true checks for RouDi and adds the same
  settings (or falls back to the network with a warning).
  Readers must not request a DEADLINE on the map topics (canopyd offers none
  on this path): canopy-view - -no-deadline, or - -shm which implies it.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- A TerrainMap sample is ~280 KB. lo has a 64 KiB MTU, so send it in
           ~60 KB datagrams (5 fragments) instead of the default 1344 B
           fragments (~210 datagrams per map). -->
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Default 9 allows 10 processes per domain; tests run more at once. -->
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
    </Discovery>
    <SharedMemory>
      <Enable>true</Enable>
      <LogLevel>warn</LogLevel>
    </SharedMemory>
    <Internal>
      <!-- Room for several whole maps in flight; capped by net.core.rmem_max /
           wmem_max (4 MiB here). Without this a burst of fragments is lost and
           has to be repaired by retransmits. -->
      <SocketReceiveBufferSize min="default" max="4MiB"/>
      <SocketSendBufferSize min="default" max="2MiB"/>
      <!-- The writer history may hold a few unacknowledged maps before
           dds_write throttles (default 500 kB is under two maps, and the
           adaptive limit starts at 30 KiB, i.e. below one map). -->
      <Watermarks>
        <WhcHigh>2MiB</WhcHigh>
        <WhcHighInit>2MiB</WhcHighInit>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
