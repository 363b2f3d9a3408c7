"""nhgen: a symbolic-to-numeric code generator for nonholonomic robotic manipulation.

The pipeline runs one way: ``gen.spec`` (YAML → validated spec) → ``gen.geometry`` and
``gen.contact`` (symbolic model) → ``gen.ir`` (kernel IR) → ``gen.emit`` (numpy / CasADi
modules written atomically under ``generated/<name>/``).
"""

__version__ = "0.1.0"
