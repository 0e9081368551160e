<?xml version="1.0"?>
<package format="2">
  <name>antenna_drake</name>
  <version>0.1.0</version>
  <description>SDFormat models of the antenna-drake 6-UPS antenna mount.</description>
  <maintainer email="antenna-drake@example.invalid">antenna-drake developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
