<?xml version="1.0" note="a > b"?>
<robot name="t"><link name="a"/></robot>
