# The C API (issue 6 grows it): libimucal_c, target imucal::capi.
