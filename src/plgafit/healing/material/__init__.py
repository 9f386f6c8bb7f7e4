"""The healing material: flow laws γ/μ(T) (:mod:`.flow`, Eq. 13 and Eq. 2) and the annealed
states along the solvent lost (:mod:`.annealing`, Eq. 14)."""
