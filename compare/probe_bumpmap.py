import mitsuba as mi, numpy as np
mi.set_variant("scalar_rgb")
# 4x3 single-channel height texture, raw
data = np.array([[0.1,0.5,0.2,0.9],[0.3,0.0,0.7,0.4],[0.8,0.6,0.1,0.2]], dtype=np.float32)[:,:,None]
tex = {'type':'bitmap','bitmap':mi.Bitmap(data),'raw':True}
t = mi.load_dict(tex)
si = mi.SurfaceInteraction3f()
for uv in [(0.3,0.4),(0.9,0.1),(0.05,0.95)]:
    si.uv = mi.Point2f(uv)
    print("grad", uv, t.eval_1_grad(si), t.eval_1(si))
b = mi.load_dict({'type':'bumpmap','scale':0.3,'h':tex,'bsdf':{'type':'diffuse','reflectance':{'type':'rgb','value':[0.5,0.5,0.5]}}})
n = mi.Normal3f(0,0,1)
si = mi.SurfaceInteraction3f()
si.n = n
si.sh_frame = mi.Frame3f(mi.Vector3f(1,0,0), mi.Vector3f(0,1,0), mi.Vector3f(0,0,1))
si.dp_du = mi.Vector3f(2.0,0.0,0.0); si.dp_dv = mi.Vector3f(0.3,1.5,0.0)
si.uv = mi.Point2f(0.3,0.4)
for wi, wo in [((0.3,0.2,0.9327379),(-0.4,0.1,0.9110434)),((-0.6,0.3,0.7416198),(0.5,-0.5,0.7071068)),((0.9,0.0,0.43588989),(-0.3,0.0,0.9539392))]:
    si.wi = mi.Vector3f(wi)
    ctx = mi.BSDFContext()
    print("bump", wi, wo, b.eval(ctx, si, mi.Vector3f(wo))[0], b.pdf(ctx, si, mi.Vector3f(wo)), b.sh_frame(si) if hasattr(b,"sh_frame") else "")
