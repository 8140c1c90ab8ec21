"""OpenCascade (OCP) layer of rbcad; works on OCP 7.9 and 8.0 (see :mod:`rbcad.occ._compat`)."""
