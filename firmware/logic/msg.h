/*
 * msg.h - what msg_table.h generates for C: the message type codes, one
 * payload struct per layout (members in wire order, no padding, so a reply is
 * built by filling the struct where the frame's payload goes), and each
 * layout's size.  Both targets are little-endian, as the wire is.
 */
#ifndef GYROCART_MSG_H
#define GYROCART_MSG_H

#include <stdint.h>

#include "logic/msg_table.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the payload structs are the wire layout only on a little-endian target"
#endif

/* MSG_<NAME>: the type code. */
enum msg_type {
#define MSG_ENUM_REQ_(NAME, TYPE, REQ, NMIN, NMAX, REP, HANDLER) MSG_##NAME = TYPE,
#define MSG_ENUM_UNS_(NAME, TYPE, LAYOUT) MSG_##NAME = TYPE,
    MSG_REQUESTS(MSG_ENUM_REQ_)
    MSG_UNSOLICITED(MSG_ENUM_UNS_)
#undef MSG_ENUM_REQ_
#undef MSG_ENUM_UNS_
};

/* Bytes of one value of each field type (a string is not in the fixed part). */
#define MSG_BYTES_U8   1
#define MSG_BYTES_U16  2
#define MSG_BYTES_U32  4
#define MSG_BYTES_I16  2
#define MSG_BYTES_STR  0
#define MSG_CTYPE_U8   uint8_t
#define MSG_CTYPE_U16  uint16_t
#define MSG_CTYPE_U32  uint32_t
#define MSG_CTYPE_I16  int16_t
/* A member of N values: a scalar for 1, an array otherwise. */
#define MSG_DIM_1
#define MSG_DIM_2 [2]
#define MSG_DIM_3 [3]
#define MSG_DIM_4 [4]
#define MSG_DIM_5 [5]
#define MSG_MEMBER_U8(FIELD, N)   uint8_t FIELD MSG_DIM_##N;
#define MSG_MEMBER_U16(FIELD, N)  uint16_t FIELD MSG_DIM_##N;
#define MSG_MEMBER_U32(FIELD, N)  uint32_t FIELD MSG_DIM_##N;
#define MSG_MEMBER_I16(FIELD, N)  int16_t FIELD MSG_DIM_##N;
#define MSG_MEMBER_STR(FIELD, N)  /* after the struct, NUL-terminated, <= N bytes */

/* MSG_SIZE_<layout>: bytes before the entries and strings; MSG_ENTRY_<layout>:
 * bytes of one entry (0: none). */
#define MSG_SIZE_F_(FIELD, TYPE, N, DOC) + MSG_BYTES_##TYPE * (N)
#define MSG_SIZE_E_(FIELD, TYPE, DOC)
#define MSG_ENTRY_F_(FIELD, TYPE, N, DOC)
#define MSG_ENTRY_E_(FIELD, TYPE, DOC) + MSG_BYTES_##TYPE
enum msg_layout_size {
#define MSG_SIZES_(L) MSG_SIZE_##L = 0 MSG_LAYOUT_##L(MSG_SIZE_F_, MSG_SIZE_E_), \
                      MSG_ENTRY_##L = 0 MSG_LAYOUT_##L(MSG_ENTRY_F_, MSG_ENTRY_E_),
    MSG_LAYOUTS(MSG_SIZES_)
#undef MSG_SIZES_
};

/* struct msg_<layout>: the fixed part; struct msg_<layout>_entry: one entry.
 * Only for the layouts the firmware builds or reads as a whole. */
#define MSG_STRUCT_F_(FIELD, TYPE, N, DOC) MSG_MEMBER_##TYPE(FIELD, N)
#define MSG_STRUCT_E_(FIELD, TYPE, DOC)
#define MSG_ENTRY_STRUCT_F_(FIELD, TYPE, N, DOC)
#define MSG_ENTRY_STRUCT_E_(FIELD, TYPE, DOC) MSG_MEMBER_##TYPE(FIELD, 1)
#define MSG_STRUCT(L) \
    struct __attribute__((packed)) msg_##L { MSG_LAYOUT_##L(MSG_STRUCT_F_, MSG_STRUCT_E_) }; \
    typedef char msg_size_check_##L[sizeof(struct msg_##L) == MSG_SIZE_##L ? 1 : -1];
#define MSG_ENTRY_STRUCT(L) \
    struct __attribute__((packed)) msg_##L##_entry { MSG_LAYOUT_##L(MSG_ENTRY_STRUCT_F_, MSG_ENTRY_STRUCT_E_) }; \
    typedef char msg_entry_check_##L[sizeof(struct msg_##L##_entry) == MSG_ENTRY_##L ? 1 : -1];

MSG_STRUCT(identity)
MSG_STRUCT(status)
MSG_STRUCT(param_desc)
MSG_STRUCT(values)
MSG_ENTRY_STRUCT(values)
MSG_ENTRY_STRUCT(param_sets)
MSG_STRUCT(storage)
MSG_STRUCT(arm_result)
MSG_STRUCT(motor_test)
MSG_STRUCT(rate)
MSG_STRUCT(telem_rate)
MSG_STRUCT(capture_status)
MSG_STRUCT(capture_data)
MSG_STRUCT(capture_record)
MSG_STRUCT(telemetry)
MSG_STRUCT(boot)

#endif
