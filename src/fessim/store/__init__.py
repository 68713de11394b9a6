"""The results folder, the trace file and the study folder's layout: the only readers and writers of results on disk."""
