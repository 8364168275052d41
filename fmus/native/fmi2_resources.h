/*
 * The path of an FMU's resources folder from the fmuResourceLocation URI a host passes to
 * fmi2Instantiate (FMI 2.0, section 2.1.7): "file:///abs/path", "file://localhost/abs/path",
 * "file:/abs/path", percent-encoded, with or without a trailing slash; on Windows
 * "file:///C:/path". Shared by both C layers (irb140_native.c, irb140_fmi2.c).
 */
#ifndef IRB140_FMI2_RESOURCES_H
#define IRB140_FMI2_RESOURCES_H

#include <stdlib.h>
#include <string.h>

/* A malloc'ed path (the caller frees it), or NULL when out of memory. */
static char *resource_path(const char *uri)
{
    const char *p = uri;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0)
            p += 9;
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
    }
#if defined(_WIN32)
    if (p[0] == '/' && p[1] && p[2] == ':') /* file:///C:/... */
        p++;
#endif
    size_t n = strlen(p), j = 0;
    char *out = malloc(n + 1);
    if (!out)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        if (p[i] == '%' && i + 2 < n + 1 && p[i + 1] && p[i + 2]) {
            char hex[3] = {p[i + 1], p[i + 2], 0};
            out[j++] = (char)strtol(hex, NULL, 16);
            i += 2;
        } else {
            out[j++] = p[i];
        }
    }
    while (j > 1 && (out[j - 1] == '/' || out[j - 1] == '\\'))
        j--;
    out[j] = 0;
    return out;
}

#endif
