"""Display: exposure, tone mapping, OpenColorIO, encodings and quantisation of scene-linear RGB.

- `encodings`: transfer functions and `Encoding` (whose primaries are entries of `phonglab.spaces`);
- `tonemap`: the tone curves;
- `ocio`: OpenColorIO display/view transforms (PyOpenColorIO loads on first use);
- `transforms`: the registry of displays and `to_display`;
- `quantize`: dither and quantisation to code values.

colour-science, colour-hdri and OpenColorIO load only when a display that needs them is used.
"""

# The modules under other names: `quantize` and `tonemap` are also the names of functions they export.
from . import encodings as _encodings
from . import ocio as _ocio
from . import quantize as _quantize
from . import tonemap as _tonemap
from . import transforms as _transforms
from .encodings import *  # noqa: F403
from .ocio import *  # noqa: F403
from .quantize import *  # noqa: F403
from .tonemap import *  # noqa: F403
from .transforms import *  # noqa: F403

__all__ = [*_encodings.__all__, *_ocio.__all__, *_quantize.__all__, *_tonemap.__all__, *_transforms.__all__]
