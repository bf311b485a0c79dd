<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS participant profile for arms on other hosts: UDP on the listed addresses only
     (no shared memory: every sample crosses the network, even between processes of one host),
     and discovery by unicast to the listed peers (no multicast needed). bench/fanout.py uses
     it as is for its two network namespaces, 10.200.15.1 and 10.200.15.2; for real machines
     copy it and put your hosts' addresses in both lists (README "Several machines").
     An address that is not on this host is ignored by the white list, so one file serves
     every host. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>hosts_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>10.200.15.1</address>
        <address>10.200.15.2</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="hosts_unicast" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>hosts_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <initialPeersList>
          <locator><udpv4><address>10.200.15.1</address></udpv4></locator>
          <locator><udpv4><address>10.200.15.2</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
