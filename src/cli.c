/* The bsphull tool. */
#include "bsphull.h"

#include <stdio.h>

int main(int argc, char **argv)
{
    (void)argv;
    if (argc < 2) {
        fprintf(stderr, "usage: bsphull compile|info|contents|trace|bisect|move ...\n");
        return 2;
    }
    return 2;
}
