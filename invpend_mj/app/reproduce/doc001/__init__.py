"""Document 001's reproduced claims and report figures (its data: ``invpend_mj.documents.doc001``)."""
