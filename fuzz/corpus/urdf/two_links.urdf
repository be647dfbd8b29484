<robot name="r">
  <link name="a"><collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>
  <link name="b"><collision><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision></link>
  <link name="c"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="d"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2" rpy="0 0 1.57"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="2" effort="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2" velocity="0.1" effort="1"/></joint>
  <joint name="j3" type="continuous"><parent link="c"/><child link="d"/><axis xyz="0 1 0"/></joint>
</robot>
