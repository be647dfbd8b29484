<?xml version="1.0" encoding="UTF-8"?>
<!-- An operator station: it may publish the confirmation, clicks, pixels and hook goals (the action's requests), and read everything the nodes publish; it serves its own parameters (rr/*_parameter*Reply) and nothing else. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="@ENCLAVE@">
      <subject_name>CN=@ENCLAVE@</subject_name>
      <validity>
        <not_before>@NOT_BEFORE@</not_before>
        <not_after>2036-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>230</max>
          </id_range>
        </domains>
        <publish>
          <topics>
            <topic>rt/rung/confirm</topic>
            <topic>rt/clicked_point</topic>
            <topic>rt/rung/pixel</topic>
            <topic>rq/rung/hook/_action/*</topic>
            <topic>ros_discovery_info</topic>
            <topic>rt/rosout</topic>
            <topic>rt/parameter_events</topic>
            <topic>rr/*_parameter*Reply</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
