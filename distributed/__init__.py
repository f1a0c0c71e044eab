"""penumbra on many machines with Ray: distributed.ray_render (the driver,
`python3 -m distributed.ray_render --help`) and distributed.scaling (its
measurements on this machine)."""
