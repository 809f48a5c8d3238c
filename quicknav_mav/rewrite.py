"""Use case: mission + obstacles -> rewritten mission + report. (Being written.)"""
