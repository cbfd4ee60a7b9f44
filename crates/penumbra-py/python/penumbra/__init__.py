"""penumbra: shadow techniques on the GPU, measured against a ray-traced reference.

    import penumbra
    scene = penumbra.Scene.builtin("columns")
    r = penumbra.Renderer(scene, width=512)
    f = r.render(technique="shadow_map", params={"filter": "pcf"})
    f.radiance      # H x W x 3 float32, what `penumbra render --out x.exr` writes
    f.visibility    # H x W x L float32, S_l per light
    a = penumbra.Renderer(scene, ambient=1.0).render(ao="gtao", ao_params={"radius": 0.5})
    a.ambient_occlusion  # H x W float32, AO of the ambient sky (1 without a method)

Frames are numpy arrays; errors are ValueError (what was asked cannot be: parameters, scenes,
values, with the CLI's message), RuntimeError (the device), OSError (a file that cannot be
written) or KeyboardInterrupt (Ctrl-C cancels long renders and builds).
"""

from ._native import Frame, Reference, Renderer, Scene, ao_methods, builtin_scenes, compare, read_exr, techniques
from .sweep import sweep, sweep_frame

__all__ = ["Frame", "Reference", "Renderer", "Scene", "ao_methods", "builtin_scenes", "compare", "read_exr", "sweep", "sweep_frame", "techniques"]
