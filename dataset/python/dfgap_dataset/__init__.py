"""DFGAP dataset reader: GAPartNet-layout rendered views as numpy arrays (no torch needed).

See views.py for the on-disk layout, the conventions and the note on pickled bbox files.
"""

from .views import *  # noqa: F401,F403  (the public names are views.__all__)
from .views import __all__  # noqa: F401
