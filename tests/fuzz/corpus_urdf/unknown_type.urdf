<robot name="t"><link name="a"/><link name="b"/>
<joint name="j1" type="spherical"><parent link="a"/><child link="b"/></joint></robot>
