"""The path: curves r(s) by arc length and their moving frames (:mod:`.curves`), timing laws
s_d(t) (:mod:`.timing`), and the tool's coordinates relative to the path (:mod:`.kinematics`)."""
