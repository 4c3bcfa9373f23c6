<robot name="t">
  <link name="café"/>
</robot>
