<?xml version="1.0" encoding="UTF-8"?>
<!-- Selene's default Cyclone DDS configuration: loopback only. On this
     kind of machine lo has no MULTICAST flag; multicast="true" makes
     Cyclone use it anyway (without it Cyclone falls back to unicast and
     runs out of participant indices at about ten processes). For a real
     network, point io.dds.config_file at your own configuration.
     What this pins: the addresses Selene advertises and sends from (lo
     only). Cyclone 0.10.2 still binds its receive sockets (discovery ports
     and the data port) to 0.0.0.0 (`ss -uanp` shows it), so datagrams sent
     to this host's other addresses still reach Cyclone. On a host with an
     exposed interface, firewall the DDS ports (7400 + 250 * domain id and
     up). -->
<CycloneDDS>
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="true"/>
      </Interfaces>
    </General>
  </Domain>
</CycloneDDS>
