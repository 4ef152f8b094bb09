/*
 * msg_desc.c - the messages' self-description (msg_table.h), as text in the
 * ELF note section .note.gyrocart.msgs: the host reads it with pyelftools
 * (gyrocart.protocol.msgdesc) and builds its codecs and docs/protocol.md's
 * tables from it.  The section is not loaded: it costs no flash, and a
 * host never needs it from the device, since the layouts are fixed for a
 * PROTO_VERSION, which HELLO and BOOT report.
 *
 * Lines: the protocol version, each layout followed by its fields in wire
 * order, then the messages:
 *   V <PROTO_VERSION>
 *   L <layout>
 *   F <field> <TYPE> <N> <meaning>     (N = *: a field of the repeated entry)
 *   R <NAME> <TYPE> <request layout> <NMIN> <NMAX> <reply layout>
 *   U <NAME> <TYPE> <layout>
 */
#include "logic/msg_table.h"

#define MSG_STR_(x) #x
#define MSG_XSTR_(x) MSG_STR_(x)
#define MSG_DESC_F_(FIELD, TYPE, N, DOC) "F " #FIELD " " #TYPE " " MSG_STR_(N) " " DOC "\\n"
#define MSG_DESC_E_(FIELD, TYPE, DOC) "F " #FIELD " " #TYPE " * " DOC "\\n"
#define MSG_DESC_L_(L) "L " #L "\\n" MSG_LAYOUT_##L(MSG_DESC_F_, MSG_DESC_E_)
#define MSG_DESC_R_(NAME, TYPE, REQ, NMIN, NMAX, REP, HANDLER) \
    "R " #NAME " " #TYPE " " #REQ " " MSG_STR_(NMIN) " " MSG_STR_(NMAX) " " #REP "\\n"
#define MSG_DESC_U_(NAME, TYPE, LAYOUT) "U " #NAME " " #TYPE " " #LAYOUT "\\n"

/* An ELF note (name "gyrocart", type 1, the text as its descriptor): the
 * linker keeps notes although nothing refers to them, and leaves them out of
 * the flash image. */
__asm__(".pushsection .note.gyrocart.msgs,\"\",@note\n"
        ".balign 4\n"
        ".long 9\n"                       /* namesz: "gyrocart" and its NUL */
        ".long 2f - 1f\n"                 /* descsz */
        ".long 1\n"                       /* type */
        ".asciz \"gyrocart\"\n"
        ".balign 4\n"
        "1: .ascii \"V " MSG_XSTR_(PROTO_VERSION) "\\n" MSG_LAYOUTS(MSG_DESC_L_) MSG_REQUESTS(MSG_DESC_R_) MSG_UNSOLICITED(MSG_DESC_U_) "\"\n"
        "2: .balign 4\n"
        ".popsection\n");
