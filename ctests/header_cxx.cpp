// The header must compile as C++ (-std=c++11 -pedantic -Werror) and link with C linkage.
#include "magpile.h"

int main() {
    magpile_config c;
    return magpile_config_default(&c, sizeof c) == MAGPILE_OK ? 0 : 1;
}
