"""The conversions of whole shapes: to exact NURBS of one degree (:mod:`.to_nurbs`) and back to native
analytic geometry (:mod:`.to_native`), and the ideas both are made of."""
