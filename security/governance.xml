<?xml version="1.0" encoding="UTF-8"?>
<!-- The domain's rules (DDS Security 1.1, in SROS2's form): no unauthenticated participant joins,
     discovery and liveliness are encrypted, every RTPS message is encrypted and authenticated
     (rtps_protection_kind), and every topic's reading and writing is checked against the
     participant's permissions. The per-topic metadata and data protection are NONE: RustDDS
     0.15.1 fails to decode its own protected submessages and payloads (SIGN or ENCRYPT there:
     the ring library's Unspecified error, nothing delivered), while whole-message protection
     works; the messages are encrypted all the same. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>230</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
