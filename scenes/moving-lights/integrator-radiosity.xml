<?xml version="1.0" encoding="utf-8"?>
<!-- Radiosity for the scenes here (-D integrator=radiosity): unlimited bounces, progressive refinement. -->
<integrator type="radiosity">
    <integer name="patch_count" value="$patch_count"/>
    <string name="display" value="$display"/>
</integrator>
