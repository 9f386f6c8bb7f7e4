"""The process that seals pores: populations of pores and their sealed shares
(:mod:`.population`), and the hold that seals a share with a stated confidence
(:mod:`.design`)."""
