"""The arm: its Pinocchio model (:mod:`.robot`) and standard inertial parameters
(:mod:`.inertia`), the simulated plant (:mod:`.plant`) with its disturbances
(:mod:`.disturbances`), and the parametrisations of the unknown parameters
(:mod:`.parametrization`)."""
