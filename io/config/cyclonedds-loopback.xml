<?xml version="1.0" encoding="UTF-8"?>
<!-- Selene's default Cyclone DDS configuration: loopback only. On this
     kind of machine lo has no MULTICAST flag; multicast="true" makes
     Cyclone use it anyway (without it Cyclone falls back to unicast and
     runs out of participant indices at about ten processes). For a real
     network, point io.dds.config_file at your own configuration. -->
<CycloneDDS>
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
    </General>
  </Domain>
</CycloneDDS>
