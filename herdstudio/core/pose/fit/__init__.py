"""The fitter's parts: the objective (IoU of the rendered skeleton, Eq. 6), the
placement of the skeleton on the photo, and the search over poses."""
