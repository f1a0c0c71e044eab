<?xml version="1.0" encoding="utf-8"?>
<!-- The path tracer of the scenes here (-D integrator=path, their default). -->
<integrator type="path">
    <integer name="max_depth" value="$max_depth"/>
</integrator>
