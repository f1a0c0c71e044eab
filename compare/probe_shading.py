import mitsuba as mi
mi.set_variant("scalar_rgb")
b = mi.load_dict({'type':'normalmap','normalmap':{'type':'rawconstant','value':[0.7,0.4,0.9]},
                  'bsdf':{'type':'diffuse','reflectance':{'type':'rgb','value':[0.5,0.5,0.5]}}})
cases=[((0.3,0.2,0.9327379),(-0.4,0.1,0.9110434)),((-0.6,0.3,0.7416198),(0.5,-0.5,0.7071068)),((0.1,0.1,0.9899495),(-0.95,0.0,0.3122499)),((0.9,0.0,0.43588989),(-0.3,0.0,0.9539392)),((-0.9,0.0,0.43588989),(0.3,0.2,0.9327379))]
for wi,wo in cases:
    si = mi.SurfaceInteraction3f(); si.wi = mi.Vector3f(wi); si.sh_frame = mi.Frame3f(mi.Vector3f(0,0,1)); si.n = mi.Normal3f(0,0,1)
    ctx = mi.BSDFContext()
    print(wi, wo, b.eval(ctx, si, mi.Vector3f(wo))[0], b.pdf(ctx, si, mi.Vector3f(wo)))
    print("frame", b.sh_frame(si) if hasattr(b,'sh_frame') else None)
