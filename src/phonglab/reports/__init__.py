"""Reports: the clamp comparison, the spectral comparison and the contact sheets they draw."""

