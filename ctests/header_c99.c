/* The header must compile as strict C99 (-std=c99 -pedantic -Werror) on its own. */
#include "magpile.h"

int main(void) {
    magpile_config c;
    return magpile_config_default(&c, sizeof c) == MAGPILE_OK ? 0 : 1;
}
