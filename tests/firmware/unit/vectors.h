/*
 * vectors.h - read the shared test vectors (the .txt files in tests/vectors) from the C
 * tests.  The files sit two directories up from tests/firmware/unit; their path is found from the test
 * source's __FILE__ (the Makefile compiles from the repository root), or from
 * $GYROCART_ROOT.  Lines are whitespace-separated hex fields, '#' comments.
 */
#ifndef GYROCART_TEST_VECTORS_H
#define GYROCART_TEST_VECTORS_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define VECTORS_OPEN(name) vectors_open(__FILE__, (name))

static inline FILE *vectors_open(const char *source, const char *name)
{
    char path[512];
    const char *root = getenv("GYROCART_ROOT");
    if (root)
        snprintf(path, sizeof path, "%s/tests/vectors/%s", root, name);
    else {
        const char *slash = strrchr(source, '/');
        int dir = slash ? (int)(slash - source) : 0;
        snprintf(path, sizeof path, "%.*s%s../../vectors/%s", dir, source, slash ? "/" : "", name);
    }
    FILE *f = fopen(path, "r");
    if (!f)
        printf("# cannot open %s\n", path);
    return f;
}

/* (static inline: a test may use only some of these helpers)
 * Decode hex text ("-" = empty) into out; returns the byte count, -1 if bad. */
static inline int vectors_hex(const char *hex, unsigned char *out, int max)
{
    if (strcmp(hex, "-") == 0)
        return 0;
    int n = (int)strlen(hex);
    if (n % 2 || n / 2 > max)
        return -1;
    for (int i = 0; i < n / 2; i++) {
        unsigned v;
        if (sscanf(hex + 2 * i, "%2x", &v) != 1)
            return -1;
        out[i] = (unsigned char)v;
    }
    return n / 2;
}

/* Next non-comment line split into up to max fields; returns the field count, -1 at EOF. */
static inline int vectors_line(FILE *f, char *line, int size, char **field, int max)
{
    while (fgets(line, size, f)) {
        if (line[0] == '#' || line[0] == '\n')
            continue;
        int n = 0;
        for (char *t = strtok(line, " \t\r\n"); t && n < max; t = strtok(0, " \t\r\n"))
            field[n++] = t;
        return n;
    }
    return -1;
}

#endif
