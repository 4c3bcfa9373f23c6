<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE robot>
<?pi skip?>
<robot name="t">
<link name="a"/><link name="b"/>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="0"/></joint>
<!-- <x><x> --><![CDATA[ <x><x> ]]><gazebo reference="a>b" o='/>'><plugin name="p"/></gazebo>
</robot>
