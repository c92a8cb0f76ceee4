"""shaderbench: a GLSL shader-prototyping workbench.

The public face is :class:`shaderbench.workbench.Workbench`; both front ends (``cli`` and
``gui``) drive it. Import it from :mod:`shaderbench.workbench` directly: this package's
``__init__`` stays light so that ``shaderbench check`` starts fast.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
