<?xml version="1.0"?>
<!-- Test input: the XML is cut off (an unclosed <joint>). -->
<robot name="broken">
  <link name="a"/>
  <link name="b"/>
  <joint name="j" type="revolute">
    <parent link="a"/>
    <child link="b"/>
</robot>
