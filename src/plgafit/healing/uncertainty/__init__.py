"""The uncertainty of healing predictions: a card's correlated inputs and their draws
(:mod:`.inputs`), and the bands of healing times they give (:mod:`.bands`)."""
