"""Write the two images of examples/composite-image.toml (run from the repository root).

pillars.png: 24 x 24 pixels, round pillars (dark: contact) of diameter 4 blocks on a period of
6 blocks. modulus.png: the same size, white on the pillars (the top of the modulus range in the
configuration) and a grey ramp between them, dark on the left to mid-grey on the right.
"""

import numpy as np
from PIL import Image

N, PERIOD, RADIUS = 24, 6, 2.0
i = np.arange(N)
# pixel centres relative to the centre of their cell of the pattern
d = (i % PERIOD) - (PERIOD - 1) / 2
inside = d[None, :] ** 2 + d[:, None] ** 2 <= RADIUS**2  # (rows, columns)
Image.fromarray(np.where(inside, 0, 255).astype(np.uint8)).save("examples/images/pillars.png")
ramp = np.broadcast_to(np.linspace(0.0, 0.5, N)[None, :], (N, N))
grey = np.where(inside, 1.0, ramp)
Image.fromarray(np.round(grey * 255).astype(np.uint8)).save("examples/images/modulus.png")
