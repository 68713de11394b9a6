"""The thesis's own studies and claims: the study matrices, each claim's check and its measured reason."""
