"""YADE scripts of the study: the contact laws as engines, the channel scene, the jamming and impact protocol."""
