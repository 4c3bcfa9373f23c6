<robot name="t">
  <!-- urdfdom accepts this: one root (r), but b and c are each other's parent, apart from r's tree. -->
  <link name="r"/><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j0" type="fixed"><parent link="r"/><child link="a"/></joint>
  <joint name="j1" type="continuous"><parent link="b"/><child link="c"/></joint>
  <joint name="j2" type="continuous"><parent link="c"/><child link="b"/></joint>
</robot>
